"""`realant demo`: one 10 s episode of the scripted gait in the MuJoCo sim, printed and plotted.

It goes through the same Gymnasium env a learner uses (``RealAntEnv(task="walk")``: the
estimator, latency and noise included), so the reward it prints is the walk task's return.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from realant_edu import robot
from realant_edu.gait import GaitParams, gait_action

DEFAULT_OUT = "realant-demo.png"
STAND_UP_SECONDS = 1.0  # the episode starts lying: blend from the lying pose into the gait


@dataclass
class DemoRollout:
    """One episode of the gait: times (T,), true positions (T, 3), joints and set-points (T, 8), return."""

    times: np.ndarray
    positions: np.ndarray
    joint_pos: np.ndarray
    joint_targets: np.ndarray
    episode_return: float
    yaw_turned: float  # rad, true, over the episode

    @property
    def distance(self) -> float:
        return float(self.positions[-1, 0] - self.positions[0, 0])

    @property
    def speed(self) -> float:
        """Mean forward speed over the episode, m/s (true tracked point, world x)."""
        return self.distance / float(self.times[-1] - self.times[0])


def demo_action(t: float, params: GaitParams = GaitParams()) -> np.ndarray:
    """The gait's action at time t, blended in from the lying pose over the first second."""
    w = min(1.0, t / STAND_UP_SECONDS)
    lying = robot.joint_targets_to_action(np.zeros(robot.NUM_JOINTS))
    return (1 - w) * lying + w * gait_action(t, params)


def rollout(backend: str = "mujoco", seed: int = 0, params: GaitParams = GaitParams()) -> DemoRollout:
    """Run one episode of the walk task with the scripted gait."""
    from realant_edu.envs import RealAntEnv

    env = RealAntEnv(task="walk", backend=backend)
    try:
        _, info = env.reset(seed=seed)
        times, pos, qs, targets = [0.0], [info["true_position"]], [env.last_measurement.joint_pos], [np.zeros(8)]
        total, truncated, k = 0.0, False, 0
        while not truncated:
            t = k * robot.CONTROL_DT
            action = demo_action(t, params)
            _, reward, _, truncated, info = env.step(action)
            total += reward
            k += 1
            times.append(k * robot.CONTROL_DT)
            pos.append(info["true_position"])
            qs.append(env.last_measurement.joint_pos)
            targets.append(robot.action_to_joint_targets(np.clip(action, -1, 1)))
    finally:
        env.close()
    targets[0] = targets[1]
    return DemoRollout(np.array(times), np.array(pos), np.array(qs), np.array(targets), total,
                       float(info["true_yaw_turned"]))


def plot(result: DemoRollout, out: str | Path) -> Path:
    """Save x(t) and the joint angles against their set-points as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    ax = axes[0]
    ax.plot(result.times, result.positions[:, 0], label="x (forward)")
    ax.plot(result.times, result.positions[:, 1], label="y (left)")
    ax.plot(result.times, result.positions[:, 2], label="z (tag height)")
    ax.set_ylabel("tracked point, m")
    ax.set_title(f"RealAnt sine trot in MuJoCo: {result.speed:+.3f} m/s forward, {result.distance:+.2f} m in "
                 f"{result.times[-1]:.0f} s")
    ax.legend(loc="upper left")
    for ax, idx, what in ((axes[1], robot.HIP_INDICES, "hip"), (axes[2], robot.ANKLE_INDICES, "ankle")):
        for n, j in enumerate(idx):
            colour = f"C{n}"
            ax.plot(result.times, np.degrees(result.joint_pos[:, j]), color=colour, label=robot.JOINT_NAMES[j])
            ax.plot(result.times, np.degrees(result.joint_targets[:, j]), color=colour, ls="--", lw=0.8)
        ax.set_ylabel(f"{what} angle, deg")
        ax.legend(loc="upper right", ncol=4, fontsize=8, title="solid: measured, dashed: set-point", title_fontsize=8)
    axes[-1].set_xlabel("time, s")
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def configure(parser: argparse.ArgumentParser):
    """`realant demo`: roll out the gait in MuJoCo for one episode and plot it."""
    parser.add_argument("--out", default=DEFAULT_OUT, help=f"PNG to write (default ./{DEFAULT_OUT})")
    parser.add_argument("--seed", type=int, default=0, help="the env's seed (start perturbation, pose noise)")
    return run


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.parent and not out.parent.exists():
        raise SystemExit(f"realant demo: the folder {out.parent} does not exist; make it or pick another --out")
    result = rollout("mujoco", seed=args.seed)
    path = plot(result, out)
    print(f"RealAnt walked {result.distance:+.3f} m in {result.times[-1]:.0f} s of MuJoCo sim: "
          f"forward speed {result.speed:+.3f} m/s (walk return {result.episode_return:+.2f}, "
          f"turned {math.degrees(result.yaw_turned):+.0f} deg)")
    print(f"plot saved to {path}")
    return 0

