"""The course's plots: each a function that returns a matplotlib Figure (Agg-safe, no display needed).

- :func:`learning_curves`: return (or any metric) against env steps / episodes / minutes, mean
  and spread over seeds, from metrics CSV files (columns episode, env_steps, minutes, return, ...).
- :func:`joint_trajectories`: the eight joints against their set-points over an episode.
- :func:`velocity_estimate`: the estimator's torso velocity against the true one (sims).
- :func:`tracking_quality`: estimated height and attitude against the truth, and where the tag was lost.
- :func:`servo_temperatures`: the eight servos' temperatures with the AX-12A's shutdown limit.

Notebooks call them (``plt.show()`` or the cell's end shows the figure); ``fig.savefig(path)``
writes it.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from realant_edu import robot as R
from realant_edu.viz.episode import EpisodeLog

X_LABELS = {"env_steps": "environment steps", "episode": "episode", "minutes": "minutes of robot experience"}


def _figure(nrows: int = 1, ncols: int = 1, **kw: Any) -> tuple[Any, Any]:
    """A pyplot Figure, so that a notebook's inline backend (or ``plt.show()``) shows it.

    Headless, matplotlib falls back to Agg by itself; scripts that draw many figures should
    ``plt.close(fig)`` after saving each.
    """
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=kw.pop("figsize", (7, 4)), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def read_metrics(path: str | Path) -> dict[str, np.ndarray]:
    """A metrics CSV as float columns (empty cells NaN), with an error naming the file."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no metrics file at {path}")
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{path} has no rows: has the run finished an episode?")
    out = {}
    for key in rows[0]:
        try:
            out[key] = np.array([float(r[key]) if r[key] not in ("", None) else np.nan for r in rows])
        except ValueError:
            continue  # a text column (e.g. a task name): not plottable
    return out


def seed_spread(xs: Sequence[np.ndarray], ys: Sequence[np.ndarray], points: int = 200,
                spread: str = "std") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mean and band over seeds on a common x grid (the range every seed covers).

    Returns (x, mean, low, high); the band is mean +- one standard deviation (``spread='std'``)
    or the min to max over seeds (``'minmax'``). One seed gives a band of zero width.
    """
    if spread not in ("std", "minmax"):
        raise ValueError(f"spread must be 'std' or 'minmax', got {spread!r}")
    lo = max(float(np.nanmin(x)) for x in xs)
    hi = min(float(np.nanmax(x)) for x in xs)
    if not hi > lo:
        x0 = np.array([lo])
        grid = np.stack([np.interp(x0, x, y) for x, y in zip(xs, ys)])
    else:
        x0 = np.linspace(lo, hi, points)
        grid = np.stack([np.interp(x0, x[np.isfinite(y)], y[np.isfinite(y)]) for x, y in zip(xs, ys)])
    mean = grid.mean(axis=0)
    if spread == "std":
        sd = grid.std(axis=0)
        return x0, mean, mean - sd, mean + sd
    return x0, mean, grid.min(axis=0), grid.max(axis=0)


def learning_curves(runs: Mapping[str, Sequence[str | Path]] | Sequence[str | Path] | str | Path,
                    x: str = "env_steps", metric: str = "return", spread: str = "std",
                    title: str | None = None, ax: Any = None) -> Any:
    """Learning curves from metrics CSVs: one line (mean over seeds) and band per label.

    ``runs``: {label: [csv of seed 0, csv of seed 1, ...]}, or a list of CSVs (one label, the
    seeds), or one CSV. ``x``: "env_steps", "episode" or "minutes".
    """
    if isinstance(runs, (str, Path)):
        runs = {Path(runs).parent.name or "run": [runs]}
    elif not isinstance(runs, Mapping):
        runs = {"run": list(runs)}
    if ax is None:
        fig, axes = _figure()
        ax = axes[0, 0]
    else:
        fig = ax.figure
    for label, paths in runs.items():
        tables = [read_metrics(p) for p in paths]
        for p, t in zip(paths, tables):
            missing = [c for c in (x, metric) if c not in t]
            if missing:
                raise ValueError(f"{p} has no column(s) {missing}; columns are {sorted(t)}")
        xs, ys = [t[x] for t in tables], [t[metric] for t in tables]
        gx, mean, low, high = seed_spread(xs, ys, spread=spread)
        n = len(tables)
        line, = ax.plot(gx, mean, label=f"{label} ({n} seed{'s' if n > 1 else ''})")
        ax.fill_between(gx, low, high, color=line.get_color(), alpha=0.25, linewidth=0)
    ax.set_xlabel(X_LABELS.get(x, x))
    ax.set_ylabel(f"episode {metric}" + (" (sum of the rewards of its steps)" if metric == "return" else ""))
    band = "one standard deviation" if spread == "std" else "min to max"
    ax.set_title(title or f"{metric}: mean over seeds, band = {band}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def joint_trajectories(log: EpisodeLog, title: str | None = None) -> Any:
    """Each joint's angle (deg) against its set-point over the episode, one panel per joint."""
    fig, axes = _figure(2, 4, figsize=(13, 5.5), sharex=True)
    t = log.time - log.time[0]
    for j, name in enumerate(R.JOINT_NAMES):
        leg, part = divmod(j, 2)
        ax = axes[part, leg]
        ax.plot(t, np.rad2deg(log.joint_pos[:, j]), label="measured")
        if log.joint_target is not None:
            ax.plot(t, np.rad2deg(log.joint_target[:, j]), "--", drawstyle="steps-post", label="set-point")
        ax.axhspan(np.rad2deg(R.JOINT_LOWER[j]), np.rad2deg(R.JOINT_UPPER[j]), color="0.9", zorder=0)
        ax.set_title(name)
        ax.grid(alpha=0.3)
        if leg == 0:
            ax.set_ylabel(f"{'hip' if part == 0 else 'ankle'} angle (deg)")
        if part == 1:
            ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title or "joint angles against set-points (grey: the joint's range)")
    return fig


def velocity_estimate(log: EpisodeLog, title: str | None = None) -> Any:
    """The estimator's torso velocity (observation 0-2) against the true velocity, x, y, z."""
    if log.observation is None:
        raise ValueError("this episode log has no observation frames: record it with record_rollout or attach()")
    fig, axes = _figure(3, 1, figsize=(8, 6.5), sharex=True)
    t = log.time - log.time[0]
    est = log.velocity_est
    for k, axis in enumerate("xyz"):
        ax = axes[k, 0]
        if log.velocity_true is not None:
            ax.plot(t, log.velocity_true[:, k], color="0.3", label="true")
        ax.plot(t, est[:, k], label="estimated (tracker + differentiator)")
        ax.set_ylabel(f"v{axis} (m/s)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title or "torso velocity, world frame: estimated against true")
    return fig


def tracking_quality(log: EpisodeLog, title: str | None = None) -> Any:
    """Height and attitude the estimator reported against the logged pose, and tag losses.

    In sim the logged pose is the truth, so the error panels show what latency and noise cost;
    on a robot it is the tracker's own pose. Grey bands mark samples where the tag was lost.
    """
    from realant_edu.estimation import rpy_from_matrix

    if log.observation is None:
        raise ValueError("this episode log has no observation frames: record it with record_rollout or attach()")
    fig, axes = _figure(3, 1, figsize=(8, 7), sharex=True)
    t = log.time - log.time[0]
    obs = log.observation
    z_est = obs[:, R.OBS_Z]
    rpy_est = np.arctan2(obs[:, R.OBS_SIN_RPY], obs[:, R.OBS_COS_RPY])
    rpy_true = np.array([rpy_from_matrix(r) for r in log.rotation])
    rpy_err = (rpy_est - rpy_true + np.pi) % (2 * np.pi) - np.pi  # wrapped: 359 deg off is 1 deg off
    ax = axes[0, 0]
    ax.plot(t, 1000 * log.position[:, 2], color="0.3", label="logged pose")
    ax.plot(t, 1000 * z_est, label="estimated (observation)")
    ax.set_ylabel("tag height z (mm)")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    for k, name in enumerate(("roll", "pitch", "yaw")):
        ax.plot(t, np.rad2deg(rpy_err[:, k]), label=name)
    ax.set_ylabel("attitude error (deg)")
    ax.legend(fontsize=8, ncol=3)
    ax = axes[2, 0]
    ax.plot(t, 1000 * (z_est - log.position[:, 2]), label="z error")
    ax.set_ylabel("height error (mm)")
    ax.set_xlabel("time (s)")
    if log.tag_visible is not None:
        lost = log.tag_visible < 0.5
        for a in axes[:, 0]:
            a.fill_between(t, 0, 1, where=lost, transform=a.get_xaxis_transform(), color="0.8", step="mid",
                           label=None)
        frac = float(np.mean(lost))
        axes[2, 0].set_title(f"tag lost in {100 * frac:.1f}% of samples (grey)", fontsize=9)
    for a in axes[:, 0]:
        a.grid(alpha=0.3)
    fig.suptitle(title or "tracking quality: estimate against the logged pose")
    return fig


def servo_temperatures(log_or_time: EpisodeLog | np.ndarray, temperature: np.ndarray | None = None,
                       limit_c: float | None = None, title: str | None = None) -> Any:
    """The eight servos' temperatures (deg C) over time, with the shutdown limit as a line.

    Takes an EpisodeLog with temperatures, or (time (T,) s, temperature (T, 8) deg C).
    ``limit_c`` defaults to the AX-12A's temperature limit register default.
    """
    if isinstance(log_or_time, EpisodeLog):
        if log_or_time.temperature is None:
            raise ValueError("this episode log has no servo temperatures (sim backends do not model them)")
        t, temp = log_or_time.time - log_or_time.time[0], log_or_time.temperature
    else:
        if temperature is None:
            raise ValueError("pass temperature (T, 8) deg C along with time (T,)")
        t, temp = np.asarray(log_or_time, dtype=np.float64), np.asarray(temperature, dtype=np.float64)
        if temp.shape != (len(t), R.NUM_JOINTS):
            raise ValueError(f"temperature must have shape ({len(t)}, {R.NUM_JOINTS}); got {temp.shape}")
    if limit_c is None:
        try:
            from realant_edu.hardware.ax12 import REGISTERS

            limit_c = float(REGISTERS["temperature_limit"].default)
        except (ImportError, KeyError, AttributeError):
            limit_c = None
    fig, axes = _figure(figsize=(8, 4))
    ax = axes[0, 0]
    for j, name in enumerate(R.JOINT_NAMES):
        ax.plot(t, temp[:, j], "-" if j % 2 == 0 else "--", label=f"{name} (ID {R.default_servo_id(j)})")
    if limit_c is not None:
        ax.axhline(limit_c, color="red", linewidth=1.5, label=f"shutdown limit {limit_c:.0f} deg C")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("servo temperature (deg C)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    ax.set_title(title or "servo temperatures")
    return fig
