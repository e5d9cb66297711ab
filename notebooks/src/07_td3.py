# Lesson 07 source (built into notebooks/07_td3.ipynb by `realant course build`).
# %% [markdown]
# # Lesson 07 - TD3 from scratch
#
# TD3 (Twin Delayed DDPG; Fujimoto, van Hoof and Meger, 2018) is an off-policy actor-critic
# method for continuous actions: a **critic** $Q(s, a)$ learns how good an action is, an
# **actor** $\pi(s)$ learns the action the critic likes best, and both learn from a
# **replay buffer** of past transitions, so every transition the robot pays for is reused
# many times. TD3 fixes DDPG's habit of overestimating Q with three tricks: twin critics
# and the minimum of the two (clipped double Q), noise on the target action (target policy
# smoothing), and a slower actor (delayed updates). You build each piece, test it against
# the library's TD3 on a batch, and then train the robot to stand up in simulation.
#
# **Time:** about 90 minutes (the full training run takes a few minutes of CPU).

# %%
import inspect
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import torch

from realant_edu import robot
from realant_edu.course import check, fast_mode, written_for
from realant_edu.rl import nets, td3
from realant_edu.rl.buffer import ReplayBuffer

written_for("0.1.0")
# two threads are faster on an idle machine; on a shared, busy one (CI) one thread is far faster
threads = 1 if fast_mode() else 2
torch.set_num_threads(threads)

# %% [markdown]
# ## 1. The replay buffer
#
# A transition is $(s, a, r, s', \text{terminated})$. The buffer is a ring of preallocated
# NumPy arrays; a batch is drawn uniformly at random. One detail matters a lot: RealAnt's
# episodes end because **time is up** (truncation), never because the MDP ended. A
# truncated step is not terminal: its target must still bootstrap from $Q(s', a')$, so the
# buffer stores `terminated` only.

# %%
rng = np.random.default_rng(0)
buffer = ReplayBuffer(robot.OBS_SIZE, robot.NUM_JOINTS, capacity=1000)
for k in range(300):
    buffer.add(rng.normal(size=robot.OBS_SIZE), rng.uniform(-1, 1, robot.NUM_JOINTS), 0.0,
               rng.normal(size=robot.OBS_SIZE), terminated=False)
batch = buffer.sample(4, rng)
print(len(buffer), {k: v.shape for k, v in batch.items()})

# %% [markdown]
# ## 2. Dense networks
#
# The RealAnt paper uses D2RL-style networks: an MLP whose every hidden layer also sees the
# raw input, concatenated to the previous layer's output. Deep and narrow, yet easy to
# train. `nets.DenseMLP` is that network; the critic's input is $[s, a]$, 124 values.

# %%
dense = nets.DenseMLP(robot.OBS_SIZE + robot.NUM_JOINTS, 1, (256, 256, 256), dense=True)
plain = nets.DenseMLP(robot.OBS_SIZE + robot.NUM_JOINTS, 1, (256, 256, 256), dense=False)
print(dense)
print("parameters: dense", sum(p.numel() for p in dense.parameters()), "plain", sum(p.numel() for p in plain.parameters()))

# %% [markdown]
# ## 3. The target: clipped double Q
#
# The critics learn by regression onto a target $y$ built from the **target networks**
# (slow copies of actor and critics):
#
# $$y = r + \gamma\,(1 - d)\,\min_{i=1,2} Q'_i(s', \tilde a')$$
#
# Taking the minimum of two independently trained critics counters the overestimation that
# maximising over a noisy Q creates.
#
# **Exercise 07.1.** Write `my_td3_target(rew, terminated, next_q, gamma)`: `rew` and
# `terminated` are tensors of shape (B,), `next_q` holds both target critics' values,
# shape (2, B). Return $y$, shape (B,).

# %% solution l07_td3_target
def my_td3_target(rew, terminated, next_q, gamma):
    ### BEGIN SOLUTION
    return rew + gamma * (1 - terminated) * next_q.min(dim=0).values
    ### END SOLUTION

# %%
td3_target = check("l07_td3_target", my_td3_target).or_reference()

# %% test l07_td3_target 2
result = check("l07_td3_target", my_td3_target, quiet=True)
assert result, result.verdict
### BEGIN HIDDEN TESTS
result = check("l07_td3_target", my_td3_target, seed=1729, quiet=True)
assert result, result.verdict
### END HIDDEN TESTS

# %% [markdown]
# ## 4. Target policy smoothing
#
# The target action is the target actor's choice plus a little clipped noise,
# $\tilde a' = \text{clip}\big(\pi'(s') + \text{clip}(\epsilon, -c, c),\ -1,\ 1\big)$ with
# $\epsilon \sim \mathcal N(0, 0.2^2)$ and $c = 0.5$: the critic is fitted to the value of a
# small neighbourhood of actions, so the actor cannot exploit a narrow, wrong peak of Q.
#
# **Exercise 07.2.** Write `my_smoothed_next_action(next_action, noise, noise_clip)`: all
# tensors of shape (B, 8) except `noise_clip`, a float.

# %% solution l07_smoothing
def my_smoothed_next_action(next_action, noise, noise_clip):
    ### BEGIN SOLUTION
    return (next_action + noise.clamp(-noise_clip, noise_clip)).clamp(-1.0, 1.0)
    ### END SOLUTION

# %%
smoothed_next_action = check("l07_smoothing", my_smoothed_next_action).or_reference()

# %% test l07_smoothing 1
result = check("l07_smoothing", my_smoothed_next_action, quiet=True)
assert result, result.verdict
### BEGIN HIDDEN TESTS
result = check("l07_smoothing", my_smoothed_next_action, seed=1729, quiet=True)
assert result, result.verdict
### END HIDDEN TESTS

# %% [markdown]
# ## 5. The critic loss and the target networks
#
# Both critics regress onto the same $y$; each has its own mean squared error, and we
# minimise their sum. After each actor step the target networks follow the online ones a
# little: $\theta' \leftarrow (1 - \tau)\,\theta' + \tau\,\theta$ with $\tau = 0.005$.
#
# **Exercise 07.3.** Write `my_critic_loss(q, y)`: `q` is (2, B), the two critics' values of
# the batch's actions; `y` is (B,). Return a scalar tensor.

# %% solution l07_critic_loss
def my_critic_loss(q, y):
    ### BEGIN SOLUTION
    return ((q - y) ** 2).mean(dim=1).sum()
    ### END SOLUTION

# %%
critic_loss = check("l07_critic_loss", my_critic_loss).or_reference()

# %% test l07_critic_loss 1
result = check("l07_critic_loss", my_critic_loss, quiet=True)
assert result, result.verdict
### BEGIN HIDDEN TESTS
result = check("l07_critic_loss", my_critic_loss, seed=1729, quiet=True)
assert result, result.verdict
### END HIDDEN TESTS

# %% [markdown]
# **Exercise 07.4.** Write `my_polyak(target, online, tau)`: for one weight tensor, return
# the target's new value.

# %% solution l07_polyak
def my_polyak(target, online, tau):
    ### BEGIN SOLUTION
    return (1 - tau) * target + tau * online
    ### END SOLUTION

# %%
polyak = check("l07_polyak", my_polyak).or_reference()

# %% test l07_polyak 1
result = check("l07_polyak", my_polyak, quiet=True)
assert result, result.verdict
### BEGIN HIDDEN TESTS
result = check("l07_polyak", my_polyak, seed=1729, quiet=True)
assert result, result.verdict
### END HIDDEN TESTS

# %% [markdown]
# ## 6. The library's TD3 is these lines
#
# `rl.td3.TD3` reads top to bottom: the target (your exercises 07.1 and 07.2) and one
# update (07.3, the delayed actor step through $Q_1$, and 07.4 via `nets.polyak_`).

# %%
print(inspect.getsource(td3.TD3.target))
print(inspect.getsource(td3.TD3.update))

# %% [markdown]
# ## 7. Train the robot to stand
#
# The RealAnt protocol: a few episodes of uniformly random actions to fill the buffer,
# then alternate one 200-step episode of collection with a block of gradient updates at its
# end (on the robot the updates run while someone puts it back in place). `rl.train.Run`
# does this, in a run folder with CSV logs and checkpoints that survive an interruption.
# In fast mode this is a smoke run of a few episodes; in full mode it is 60 episodes
# (10 minutes of robot time), a few minutes of CPU.

# %%
from realant_edu.rl.train import Run, TrainConfig

if fast_mode():
    episodes, random_episodes, updates, eval_every = 3, 2, 20, 0
else:
    episodes, random_episodes, updates, eval_every = 60, 10, 200, 10
workdir = Path(tempfile.mkdtemp(prefix="realant-td3-"))
cfg = TrainConfig(algo="td3", task="stand", episodes=episodes, random_episodes=random_episodes,
                  eval_every=eval_every, eval_episodes=2, seed=0, threads=threads)
run = Run.create(workdir / "td3-stand", cfg, {"updates_per_episode": updates})
run.train(progress=False)
print(f"{run.episodes_done} episodes, {run.env_steps} steps = {run.env_steps * robot.CONTROL_DT / 60:.1f} "
      f"minutes of robot time, {run.agent.updates} updates; run folder {run.path}")

# %%
from realant_edu.viz import learning_curves

learning_curves(run.path / "metrics.csv", x="episode")
plt.show()

# %% [markdown]
# Stand's reward is $-(z - 0.12)^2$ per step, so a return of 0 is a robot that stands at
# 0.12 m for all 200 steps; lying still scores about $-200 \cdot 0.072^2 \approx -1.0$.
# Watch the learned policy (deterministic: no exploration noise):

# %%
from realant_edu.viz import record_rollout, show_replay

env = run.collector.env
log = record_rollout(env, lambda obs: run.agent.act(obs, deterministic=True),
                     steps=40 if fast_mode() else robot.EPISODE_STEPS, seed=123)
print(f"final tag height {log.position[-1, 2]:.3f} m (goal 0.12)")
show_replay(log)

# %% [markdown]
# The same run from a terminal: `realant train --algo td3 --task stand --episodes 60`.
#
# ## What next
#
# Lesson 08 replaces the deterministic actor with a stochastic one (SAC) and the two
# critics with an ensemble (REDQ). Worksheet `worksheets/07_td3.md` has the target to work
# out by hand on a tiny batch.
