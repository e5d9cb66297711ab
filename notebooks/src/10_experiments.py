# Lesson 10 source (built into notebooks/10_experiments.ipynb by `realant course build`).
# %% [markdown]
# # Lesson 10 - Experiments
#
# You now have every piece: the robot's contract, its servos and camera, the estimator, the
# simulator with latency and noise, tasks, and three learners. This lesson is about asking
# questions of them the way the RealAnt paper did, and answering with evidence: how much
# does latency hurt, does noise matter, do dense networks help, does a policy survive a
# slippery floor? It ends with ideas for a project of your own.
#
# Runs are short in fast mode (a smoke test) and a few minutes each in full mode. A
# conclusion needs **several seeds**: one run per setting shows you how to run the
# experiment, not its answer.
#
# **Time:** 60 minutes, plus as much compute as you give it.

# %%
import tempfile
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import torch

from realant_edu import gait, robot
from realant_edu.course import check, fast_mode, written_for
from realant_edu.rl.train import Run, TrainConfig
from realant_edu.viz import learning_curves

written_for("0.1.0")
threads = 1 if fast_mode() else 2
torch.set_num_threads(threads)
workdir = Path(tempfile.mkdtemp(prefix="realant-experiments-"))

# %% [markdown]
# ## 1. Scoring a policy
#
# Learning curves are noisy, and so is any one evaluation episode. A simple, honest summary
# of $n$ evaluation episodes is **mean minus standard deviation**: it rewards policies that
# are good every time.
#
# **Exercise 10.1.** Write `my_score(values)`: the mean minus the (population) standard
# deviation of an array of evaluation results; raise `ValueError` for an empty array.

# %% solution l10_score
def my_score(values):
    ### BEGIN SOLUTION
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        raise ValueError("no evaluation results")
    return float(values.mean() - values.std())
    ### END SOLUTION

# %%
score = check("l10_score", my_score).or_reference()
print("a steady walker:", score([1.0, 1.1, 0.9]), " an erratic one:", score([2.0, 0.1, 0.9]))

# %% test l10_score 1
result = check("l10_score", my_score, quiet=True)
assert result, result.verdict
### BEGIN HIDDEN TESTS
result = check("l10_score", my_score, seed=1729, quiet=True)
assert result, result.verdict
### END HIDDEN TESTS

# %% [markdown]
# ## 2. A harness for short runs
#
# One function runs TD3 on a task with a given latency, noise and network, and returns its
# run folder; `evaluate` runs deterministic episodes of the result and reports the true
# values the simulator knows.

# %%
from realant_edu.rl.train import evaluate

if fast_mode():
    EPISODES, RANDOM, UPDATES, EVALS = 2, 1, 10, 1
else:
    EPISODES, RANDOM, UPDATES, EVALS = 40, 10, 200, 5


def short_run(name, task="stand", seed=0, agent=None, **env_settings):
    cfg = TrainConfig(algo="td3", task=task, episodes=EPISODES, random_episodes=RANDOM, eval_every=0, seed=seed,
                      threads=threads, **env_settings)
    run = Run.create(workdir / f"{name}-seed{seed}", cfg, {"updates_per_episode": UPDATES, **(agent or {})})
    t0 = time.perf_counter()
    run.train(progress=False)
    result = evaluate(run.collector, run.agent, EVALS, seed=100 + seed)
    run.collector.close()
    print(f"{name:12s} seed {seed}: {time.perf_counter() - t0:5.0f} s, eval return {result['return']:+.3f}")
    return run.path, result

# %% [markdown]
# ## 3. Latency
#
# The paper delayed the body's pose in MuJoCo (TD3, up to 10 steps, 500 ms) and found that
# stacking past observations - more of them than the latency - deals with even such long
# delays. Here each run keeps the default stack of 4 frames; try latencies beyond it (raise
# `EPISODES` and add seeds when you have time):

# %%
latency_runs = {}
for latency in ((0, 4) if fast_mode() else (0, 2, 4)):
    path, result = short_run(f"latency{latency}", latency_steps=latency)
    latency_runs[f"latency {latency} steps"] = [path / "metrics.csv"]
learning_curves(latency_runs, x="episode", title="TD3 on stand, by pose latency")
plt.show()

# %% [markdown]
# ## 4. Noise
#
# Pose noise enters the rewards (stand's reward reads the estimated z). The paper found
# learning sensitive to noise on the body position, from which the rewards are derived, and
# robust to noise on the orientation. Compare its 0.01 with none and with three times as much:

# %%
noise_runs = {}
for sigma in ((0.0, 0.03) if fast_mode() else (0.0, 0.01, 0.03)):
    path, result = short_run(f"noise{sigma}", xyz_noise=sigma, rpy_noise=sigma)
    noise_runs[f"noise sigma {sigma}"] = [path / "metrics.csv"]
learning_curves(noise_runs, x="episode", title="TD3 on stand, by pose noise")
plt.show()

# %% [markdown]
# ## 5. Dense against plain networks
#
# D2RL's dense connections feed the input to every hidden layer. Does it matter here?

# %%
net_runs = {}
for dense in (True, False):
    path, result = short_run("dense" if dense else "plain", agent={"dense": dense})
    net_runs["dense (D2RL)" if dense else "plain MLP"] = [path / "metrics.csv"]
learning_curves(net_runs, x="episode", title="TD3 on stand, by network")
plt.show()

# %% [markdown]
# ## 6. Surfaces
#
# The paper tested its walking policy on vinyl, hardwood, a rug, cardboard and a plastic
# floor protector: the speed changed with friction, but it walked on all of them. In sim,
# floor friction is a backend parameter. The scripted gait of lesson 06 (with its best
# phase from there, `ankle_lag` -90 deg at 1 Hz, a starting point only) on four floors:

# %%
params = gait.GaitParams(ankle_lag=-90.0, frequency=1.0)
seconds = 2.0 if fast_mode() else 10.0
frictions = (0.3, 1.2) if fast_mode() else (0.3, 0.5, 0.8, 1.2)
speeds = []
for mu in frictions:
    sim = gait.make_sim("mujoco", friction=mu)
    speeds.append(gait.run_gait(sim, seconds, params).speed)
    sim.close()
plt.figure(figsize=(5, 3))
plt.plot(frictions, speeds, "o-")
plt.xlabel("floor friction coefficient"); plt.ylabel("forward speed (m/s)"); plt.title("the trot on different floors")
plt.show()

# %% [markdown]
# ## 7. Ideas for a project
#
# Each is a question, a measurement and a comparison; pick one, write down what you expect
# before running it, and report mean minus std over at least three seeds.
#
# - **Latency on the robot.** Measure your webcam's latency (`docs/tracking.md` explains
#   how; `vision.latency.latency_to_steps` turns it into steps) and train in sim with that
#   latency and without. Which transfers better to the robot (or the virtual robot)?
# - **The estimator.** Train with `true_velocities=True` (no estimation) and with a 3-, 5-
#   and 9-point differentiator (`differentiator_length`). Does a smoother, older velocity
#   help or hurt walk?
# - **Frame stacking.** Train with `stack=1` and `stack=4` at 0 and 4 steps of latency. Is
#   the interaction what lesson 04 predicts?
# - **Update-to-data ratio.** REDQ with 200, 1000 and 2000 updates per episode: learning per
#   minute of robot time against learning per minute of wall clock.
# - **A new task.** Write a `tasks.Task` for "walk backwards" or "stand on three legs", with
#   a reward that cannot be gamed; test it on the scripted gait first.
# - **Sim to real.** Train walk in MuJoCo, evaluate in PyBullet (a different contact model),
#   then on the virtual robot: where does the speed drop?
# - **Surfaces.** Train on one friction and evaluate on others, as the paper did.
#
# Log every run's config (the run folder does this) and keep the ones that failed too. Fill
# in `worksheets/lab_training_log.md` for robot runs.
