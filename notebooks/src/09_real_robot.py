# Lesson 09 source (built into notebooks/09_real_robot.ipynb by `realant course build`).
# %% [markdown]
# # Lesson 09 - The real robot (or the virtual one)
#
# Everything so far ran in simulation. This lesson runs the same env, the same estimator
# and the same learner on hardware. Without a robot, the **virtual robot** stands in: the
# real board driver talks over a real serial port (a pty) to an emulated OpenCM9.04 board
# and eight emulated AX-12As, whose joints move a MuJoCo body **in real time**. The code
# path is the robot's, down to the bytes on the wire.
#
# Pick the backend here; this is the only line that changes between the virtual and the
# real robot:

# %%
import os

BACKEND = os.environ.get("REALANT_BACKEND", "virtual")  # "real": start `realant robot up --port ...` first

# %% [markdown]
# **Time:** about 90 minutes, plus training time. **You need:** nothing for the virtual
# robot; for the real one, a built and wired RealAnt (see `hardware/`), its board flashed,
# the camera and tags set up (lesson 03), and a partner.

# %%
import math
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import torch

from realant_edu import robot
from realant_edu.course import check, fast_mode, written_for

written_for("0.1.0")
threads = 1 if fast_mode() else 2
torch.set_num_threads(threads)

# %% [markdown]
# ## 1. Safety first
#
# Go through `worksheets/lab_safety_checklist.md` with your partner before the first power
# on, every session. The three rules the software enforces (read `hardware/safety.md`):
#
# 1. **The torque limit stays at half** (0.75 N m): a leg caught under the body stalls
#    instead of stripping a gear.
# 2. **Episodes are 10 seconds, then the robot rests** while the learner updates.
# 3. **Watch the temperatures**: the board cuts torque on all servos above 65 deg C; the
#    AX-12A itself shuts down at 70 deg C. Pause when a servo passes about 55 deg C.
#
# And: one person holds the robot's "off" (the power switch or the USB cable) whenever a
# policy runs; nothing runs unattended.
#
# ## 2. Calibration
#
# Each joint's servo is mounted its own way: the calibration says which servo ID drives the
# joint, which register value is its zero, and whether the servo is mirrored. `realant board
# calibrate` finds it with you: torque off, you hold each joint at its zero, then turn it
# about 30 degrees the positive way (lesson 01's signs), and it watches which servo moved and
# which way.
#
# **Exercise 09.1.** Write `my_joint_calibration(servo_id, units_at_zero, units_turned)`:
# return `robot.JointCalibration(servo_id, offset, direction)`. If the servo moved fewer than
# `MIN_TURN_UNITS` units, raise `ValueError` (too small a turn to trust its direction).

# %% solution l09_joint_calibration
from realant_edu.hardware.calibrate import MIN_TURN_UNITS


def my_joint_calibration(servo_id, units_at_zero, units_turned):
    ### BEGIN SOLUTION
    delta = units_turned - units_at_zero
    if abs(delta) < MIN_TURN_UNITS:
        raise ValueError(f"turned only {delta:+.0f} units: turn further")
    return robot.JointCalibration(servo_id, float(units_at_zero), 1 if delta > 0 else -1)
    ### END SOLUTION

# %%
joint_calibration = check("l09_joint_calibration", my_joint_calibration).or_reference()
print(joint_calibration(4, 530, 420))

# %% test l09_joint_calibration 1
result = check("l09_joint_calibration", my_joint_calibration, quiet=True)
assert result, result.verdict
### BEGIN HIDDEN TESTS
result = check("l09_joint_calibration", my_joint_calibration, seed=1729, quiet=True)
assert result, result.verdict
### END HIDDEN TESTS

# %% [markdown]
# What a wrong calibration does: here is a virtual robot whose back-left ankle servo is
# mounted mirrored. A driver that believes the default calibration sends that ankle the
# wrong way, and the robot stands lopsided; with the right calibration it stands level.
# (The virtual backend runs in real time: each step takes 50 ms.)

# %%
from realant_edu.estimation import rpy_from_matrix

mirrored = robot.Calibration({
    name: robot.JointCalibration(robot.default_servo_id(i), robot.SERVO_CENTRE, -1 if name == "bl_ankle" else 1)
    for i, name in enumerate(robot.JOINT_NAMES)})
stand_action = robot.joint_targets_to_action(robot.standing_joint_angles())
for label, believed in (("default calibration", robot.Calibration.default()), ("right calibration", mirrored)):
    env = gym.make("RealAnt-Stand-v0", backend="virtual", max_episode_steps=30,
                   backend_kwargs={"mounting": mirrored, "calibration": believed})
    obs, info = env.reset(seed=0)
    for _ in range(30):
        obs, reward, terminated, truncated, info = env.step(stand_action)
    roll, pitch, _ = np.degrees(rpy_from_matrix(info["true_rotation"]))
    print(f"{label:20s}: tag at {info['true_position'][2]:.3f} m, roll {roll:+.1f} deg, pitch {pitch:+.1f} deg")
    env.close()

# %% [markdown]
# Calibrations are YAML files: `robot.Calibration.save("robot.yaml")` and
# `robot.Calibration.load(...)`; `realant board calibrate` writes one.
#
# ## 3. The same env on the robot
#
# With `backend="virtual"` the env builds the virtual board in this process. With
# `backend="real"` it connects to the robot's processes instead (next section). Either
# way, the policy sees the same 116 numbers. Here is one second of the mid-range action,
# timed:

# %%
env = gym.make("RealAnt-Stand-v0", backend=BACKEND, max_episode_steps=20)
obs, info = env.reset(seed=0)
t0 = time.perf_counter()
for _ in range(20):
    obs, reward, terminated, truncated, info = env.step(np.zeros(robot.NUM_JOINTS))
elapsed = time.perf_counter() - t0
print(f"20 steps in {elapsed:.2f} s ({elapsed / 20 * 1000:.0f} ms a step; the robot's clock is 50 ms)")
print("joint angles (deg):", np.round(np.degrees(obs[-robot.OBS_FRAME_SIZE:][robot.OBS_JOINT_POS]), 1))
env.close()

# %% [markdown]
# ## 4. The four processes
#
# On a real robot, one Python process cannot do everything at 20 Hz: the camera, the
# board and the learner's updates all compete. `realant robot up` starts them as
# separate processes talking ZeroMQ on loopback (or, with CURVE keys, across machines):
#
# | process | does | talks to |
# |---|---|---|
# | control | owns the serial port: sends set-points, reads telemetry, enforces the safety limits | the board |
# | pose | owns the camera: runs the tracker of lesson 03, publishes timestamped poses | the camera |
# | rollout server | runs episodes with the env (`backend="real"`), logs them | control, pose |
# | training client | the learner of lessons 07-08: sends actor weights, receives episodes, updates | rollout server |
#
# In a terminal (the virtual robot needs no hardware; the real one needs its port and camera):
#
#     realant robot up --virtual
#     realant robot up --port /dev/ttyACM0 --camera 0 --calibration robot.yaml --camera-calibration camera.yaml
#     realant robot train --run runs/stand1 --task stand --algo td3 --episodes 60
#
# Messages are msgpack with a versioned schema (`realant robot messages` prints them), never
# pickle: nothing that arrives over a socket can run code.
#
# ## 5. Train stand on the robot
#
# The same `Run` as in lesson 07, fed by the robot. In fast mode: a smoke run of two
# short episodes; in full mode: 30 episodes of 10 s (5 minutes of robot time, 10 minutes
# with the updates), enough for TD3 to start standing. Keep an eye on the temperatures
# between episodes (the virtual servos heat too).

# %%
from realant_edu.rl.collect import EnvCollector
from realant_edu.rl.train import Run, TrainConfig

steps = 40 if fast_mode() else robot.EPISODE_STEPS
episodes, random_episodes, updates = (2, 1, 10) if fast_mode() else (30, 5, 200)
cfg = TrainConfig(algo="td3", task="stand", backend=BACKEND, episodes=episodes, random_episodes=random_episodes,
                  eval_every=0, seed=0, threads=threads)
path = Path(tempfile.mkdtemp(prefix="realant-robot-")) / "td3-stand"
for attempt in range(5):
    env = gym.make("RealAnt-Stand-v0", backend=BACKEND, max_episode_steps=steps)
    try:
        if path.exists():  # a fault interrupted the run: it was saved, so continue it
            run = Run.open(path, collector=EnvCollector(env))
        else:
            run = Run.create(path, cfg, {"updates_per_episode": updates}, collector=EnvCollector(env))
        run.train(progress=False)
        break
    except RuntimeError as fault:  # BoardError, RobotFault: the servos are relaxed, the run is saved
        print(f"robot fault after {run.episodes_done} episodes: {fault}; resuming the saved run")
    finally:
        env.close()
print(f"{run.episodes_done} episodes on the {BACKEND} robot, {run.env_steps * robot.CONTROL_DT:.0f} s of robot time")

# %%
from realant_edu.viz import learning_curves

learning_curves(run.path / "metrics.csv", x="minutes")
plt.show()

# %% [markdown]
# Fill in `worksheets/lab_training_log.md` as you go: the seed, each block's episodes, the
# servo temperatures, anything that went wrong. On the real robot the run folder survives
# Ctrl-C and faults (`Run.open(path).train()` continues it).
#
# ## What next
#
# Lesson 10: experiments of your own.
