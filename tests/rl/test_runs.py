"""Run folders: smoke runs of each learner, save/load/resume, interruption, bad input."""

import dataclasses
import json

import numpy as np
import pytest
import torch

from realant_edu import robot
from realant_edu.rl.checkpoint import CheckpointError, CheckpointWarning, load_agent, save_agent
from realant_edu.rl.plot import read_csv
from realant_edu.rl.train import Run, TrainConfig, make_agent

OBS, ACT = robot.OBS_SIZE, robot.NUM_JOINTS
SMALL = {"hidden": [32, 32, 32], "batch_size": 32}


def _cfg(algo, **kw):
    base = dict(algo=algo, task="stand", episodes=3, random_episodes=1, eval_every=2, eval_episodes=1, threads=1)
    return TrainConfig(**{**base, **kw})


@pytest.mark.parametrize("algo", ["td3", "sac", "redq"])
def test_smoke_run_of_each_learner(tmp_path, algo):
    """3 episodes (600 env steps), 40 updates after each but the first: logs, eval, checkpoint."""
    run = Run.create(tmp_path / algo, _cfg(algo), {**SMALL, "updates_per_episode": 40})
    run.train(progress=False)
    rows = read_csv(tmp_path / algo / "metrics.csv")
    assert rows["episode"].tolist() == [1, 2, 3] and rows["env_steps"].tolist() == [200, 400, 600]
    np.testing.assert_allclose(rows["minutes"], [10 / 60, 20 / 60, 30 / 60])
    assert rows["random"].tolist() == [1, 0, 0] and np.all(rows["update_time_s"] > 0)
    assert np.all(np.isfinite(rows["return"])) and np.all(np.isfinite(rows["true_distance"]))
    assert run.agent.updates == 3 * 40 and len(run.buffer) == 600
    ev = read_csv(tmp_path / algo / "eval.csv")
    assert ev["episode"].tolist() == [2] and np.isfinite(ev["true_speed"]).all()
    for p in run.agent.parameters():
        assert torch.isfinite(p).all()


def _batch(rng):
    """A random batch of 32 RealAnt-sized transitions."""
    return {"obs": rng.normal(size=(32, OBS)).astype(np.float32), "act": rng.uniform(-1, 1, (32, ACT)).astype(np.float32),
            "rew": rng.normal(size=32).astype(np.float32), "next_obs": rng.normal(size=(32, OBS)).astype(np.float32),
            "terminated": np.zeros(32, np.float32)}


@pytest.mark.parametrize("algo", ["td3", "redq"])
def test_checkpoint_load_gives_identical_next_actions(tmp_path, algo):
    agent = make_agent(algo, OBS, ACT, SMALL, seed=3)
    rng = np.random.default_rng(0)
    batch = _batch(rng)
    for _ in range(25):  # optimiser moments and step counts are non-trivial
        agent.update(batch)
    save_agent(agent, tmp_path / "ck", algo, dataclasses.asdict(agent.cfg))
    other = make_agent(algo, OBS, ACT, SMALL, seed=99)
    load_agent(other, tmp_path / "ck")
    obs = rng.normal(size=OBS).astype(np.float32)
    np.testing.assert_array_equal(other.act(obs, deterministic=True), agent.act(obs, deterministic=True))
    np.testing.assert_array_equal(other.act(obs), agent.act(obs))  # exploration noise: same generator state
    agent.update(batch), other.update(batch)  # and the next update is the same
    for p, q in zip(agent.parameters(), other.parameters()):
        torch.testing.assert_close(p, q, rtol=0, atol=0)


def test_resume_continues_exactly_like_an_uninterrupted_run(tmp_path):
    cfg = _cfg("td3", episodes=4, eval_every=0)
    agent_cfg = {**SMALL, "updates_per_episode": 30}
    whole = Run.create(tmp_path / "whole", cfg, agent_cfg)
    whole.train(progress=False)
    part = Run.create(tmp_path / "part", dataclasses.replace(cfg, episodes=2), agent_cfg)
    part.train(progress=False)
    resumed = Run.open(tmp_path / "part", episodes=4)
    resumed.train(progress=False)
    obs = np.linspace(-1, 1, OBS).astype(np.float32)
    np.testing.assert_array_equal(resumed.agent.act(obs, True), whole.agent.act(obs, True))
    a = read_csv(tmp_path / "whole" / "metrics.csv")
    b = read_csv(tmp_path / "part" / "metrics.csv")
    np.testing.assert_array_equal(a["return"], b["return"])


def test_a_stop_between_replay_and_checkpoint_does_not_store_an_episode_twice(tmp_path):
    cfg = _cfg("td3", episodes=2, eval_every=0)
    run = Run.create(tmp_path / "r", cfg, {**SMALL, "updates_per_episode": 5})
    run.train(progress=False)
    old_checkpoint = {p.name: p.read_bytes() for p in (tmp_path / "r").glob("checkpoint*")}
    run.cfg = dataclasses.replace(cfg, episodes=3)
    run.train(progress=False)  # episode 3 saved ...
    for name, data in old_checkpoint.items():  # ... but as if stopped before its checkpoint was written
        (tmp_path / "r" / name).write_bytes(data)
    resumed = Run.open(tmp_path / "r", episodes=3)
    assert resumed.episodes_done == 2 and len(resumed.buffer) == resumed.env_steps == 400
    resumed.train(progress=False)
    assert len(resumed.buffer) == 600


class _Boom(Exception):
    pass


def test_an_exception_mid_block_saves_and_resume_finishes_the_block(tmp_path):
    cfg = _cfg("td3", episodes=3, eval_every=0)
    run = Run.create(tmp_path / "r", cfg, {**SMALL, "updates_per_episode": 30})
    update = run.agent.update
    calls = {"n": 0}

    def failing_update(batch):
        calls["n"] += 1
        if calls["n"] == 45:  # in the middle of episode 2's block
            raise _Boom("simulated crash")
        return update(batch)

    run.agent.update = failing_update
    with pytest.raises(_Boom):
        run.train(progress=False)
    meta = json.loads((tmp_path / "r" / "checkpoint.json").read_text())
    assert meta["loop"]["episodes_done"] == 2 and meta["loop"]["pending_updates"] == 16
    assert meta["updates"] == 44
    resumed = Run.open(tmp_path / "r")
    assert len(resumed.buffer) == 400
    resumed.train(progress=False)
    assert resumed.agent.updates == 90
    rows = read_csv(tmp_path / "r" / "metrics.csv")
    assert rows["episode"].tolist() == [1, 2, 3]


def test_bad_input_errors(tmp_path):
    cfg = _cfg("td3", episodes=1, eval_every=0)
    Run.create(tmp_path / "r", cfg, SMALL).train(progress=False)
    with pytest.raises(FileExistsError, match="already exists: resume it with --resume"):
        Run.create(tmp_path / "r", cfg, SMALL)
    with pytest.raises(FileNotFoundError, match="not a run folder"):
        Run.open(tmp_path / "nothing")
    with pytest.raises(ValueError, match="unknown task 'jump'"):
        Run.create(tmp_path / "x", dataclasses.replace(cfg, task="jump"), SMALL)
    with pytest.raises(ValueError, match="unknown TD3Config field"):
        Run.create(tmp_path / "y", cfg, {"n_critics": 3})
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
    # A checkpoint of another architecture: a clear error naming the tensors that differ.
    other = make_agent("td3", OBS, ACT, {"hidden": [64, 64, 64]})
    with pytest.raises(ValueError, match="does not fit this TD3.*build the agent with the checkpoint's config"):
        load_agent(other, tmp_path / "r" / "checkpoint")
    with pytest.raises(ValueError, match="does not fit this REDQ"):
        load_agent(make_agent("redq", OBS, ACT, SMALL), tmp_path / "r" / "checkpoint")
    # A corrupt or truncated file.
    ck = tmp_path / "r" / "checkpoint.safetensors"
    ck.write_bytes(ck.read_bytes()[:1000])
    with pytest.raises(ValueError, match="corrupt or truncated"):
        load_agent(make_agent("td3", OBS, ACT, SMALL), tmp_path / "r" / "checkpoint")
    (tmp_path / "r" / "checkpoint.json").write_text("{not json")
    with pytest.raises(ValueError, match="cannot read checkpoint metadata"):
        load_agent(make_agent("td3", OBS, ACT, SMALL), tmp_path / "r" / "checkpoint")


@pytest.mark.parametrize("name", ["redq-v2", "td3-plain-v2"])
def test_a_v2_checkpoint_loads_into_the_new_critic_layout_and_continues(name):
    """tests/rl/data holds checkpoints written by realant_edu before the critics' layout of
    format v3 (d417886: the raw input's weights in one w_x, the biases apart), with the critics'
    Q values after the update that version made next. Loaded now, weights and Adam moments
    migrated, the same next update gives the same Q values (to float rounding)."""
    from pathlib import Path

    data = Path(__file__).parent / "data"
    expected = json.loads((data / f"{name}.expected.json").read_text())
    agent = make_agent(expected["algo"], OBS, ACT, expected["config"], seed=99)
    load_agent(agent, data / name)
    _assert_next_update_as_recorded(agent, expected)


def _assert_next_update_as_recorded(agent, expected):
    rng = np.random.default_rng(0)
    for _ in range(6):  # the batches the checkpoint was trained on
        _batch(rng)
    agent.update(_batch(rng))
    probe = np.random.default_rng(1)
    obs = torch.as_tensor(probe.normal(size=(5, OBS)).astype(np.float32))
    act = torch.as_tensor(probe.uniform(-1, 1, (5, ACT)).astype(np.float32))
    with torch.no_grad():
        q = agent.critic(obs, act)
    torch.testing.assert_close(q, torch.tensor(expected["q_after_next_update"]), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("input_major", [True, False])
def test_a_v1_checkpoint_with_input_major_critic_weights_loads_and_continues(tmp_path, input_major):
    """Checkpoints of realant_edu 0.1.0 (format v1, no hash) stored the critics' w_x as (in, N,
    widths), the last of them member-major already: the v2 fixture rewritten either way loads,
    with a warning, through both migrations."""
    from pathlib import Path

    from safetensors.torch import load_file, save_file

    data = Path(__file__).parent / "data"
    tensors = load_file(str(data / "redq-v2.safetensors"))
    for k in ("agent/critic.w_x", "agent/critic_target.w_x", "optim/critic/0/exp_avg", "optim/critic/0/exp_avg_sq"):
        if input_major:
            tensors[k] = tensors[k].transpose(0, 1).contiguous()
    save_file(tensors, str(tmp_path / "ck.safetensors"))
    meta = json.loads((data / "redq-v2.json").read_text())
    meta.pop("tensors_sha256")  # v1 files had no hash: they load with a warning
    (tmp_path / "ck.json").write_text(json.dumps({**meta, "format": "realant_edu.rl checkpoint v1"}))
    expected = json.loads((data / "redq-v2.expected.json").read_text())
    agent = make_agent("redq", OBS, ACT, expected["config"], seed=99)
    with pytest.warns(CheckpointWarning):
        load_agent(agent, tmp_path / "ck")
    _assert_next_update_as_recorded(agent, expected)


def test_a_v2_checkpoint_whose_critic_state_does_not_migrate_is_a_checkpoint_error(tmp_path):
    """A consistent v2 file (its hash matches) with an optimiser state for a parameter the v2
    critic never had: a CheckpointError, not the migration's IndexError."""
    import hashlib
    from pathlib import Path

    from safetensors.torch import load_file, save_file

    data = Path(__file__).parent / "data"
    tensors = load_file(str(data / "redq-v2.safetensors"))
    tensors["optim/critic/42/exp_avg"] = torch.zeros(3)
    save_file(tensors, str(tmp_path / "ck.safetensors"))
    meta = json.loads((data / "redq-v2.json").read_text())
    meta["tensors_sha256"] = hashlib.sha256((tmp_path / "ck.safetensors").read_bytes()).hexdigest()
    (tmp_path / "ck.json").write_text(json.dumps(meta))
    expected = json.loads((data / "redq-v2.expected.json").read_text())
    with pytest.raises(CheckpointError, match=r"checkpoint v2\) does not migrate.*IndexError"):
        load_agent(make_agent("redq", OBS, ACT, expected["config"]), tmp_path / "ck")
