"""A short stand run in MuJoCo improves measurably over the random policy.

Stand (reward -(z - 0.12)^2 per step) is the cheapest task to show learning: TD3 (small
64-unit networks, batch 128) with three random episodes and 600 updates in all (a few
seconds on a free core) gets the deterministic policy's return near the best possible 0
(-0.043 measured), where random actions score -0.32 on the same five starts (they often
tip the robot). About 80 s of CPU time. A constant action of 0.5 on every joint scores about -0.03 and all zeros
about -0.27, so the test demands the policy found a standing posture, not just stillness.
"""

import pytest

from realant_edu.rl.train import Run, TrainConfig, evaluate


@pytest.mark.slow
@pytest.mark.timeout(900)  # a few seconds on a free machine; generous for a crowded CI box
def test_td3_learns_to_stand_better_than_random(tmp_path):
    cfg = TrainConfig(algo="td3", task="stand", episodes=5, random_episodes=3, eval_every=0, seed=0, threads=2)
    run = Run.create(tmp_path / "stand", cfg, {"hidden": [64, 64, 64], "batch_size": 128, "updates_per_episode": 200})
    random_policy = evaluate(run.collector, None, 5, seed=123)["return"]
    run.train(progress=False)
    trained = evaluate(run.collector, run.agent, 5, seed=123)
    print(f"stand return over 5 starts: random {random_policy:.3f}, TD3 after 5 episodes {trained['return']:.3f}")
    assert trained["return"] > random_policy + 0.2
    assert trained["return"] > -0.15  # better than doing nothing (-0.27): |z - 0.12| under 2.7 cm rms
    assert abs(trained["true_distance"]) < 0.5  # standing, not wandering off
