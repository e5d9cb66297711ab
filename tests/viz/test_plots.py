"""Each plot returns a Figure with labelled axes and units, and draws the numbers it is given."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from matplotlib.figure import Figure

from realant_edu.viz import plots


@pytest.fixture(autouse=True)
def _close_figures():
    import matplotlib.pyplot as plt

    yield
    plt.close("all")


def _labels(fig):
    return [ax.get_ylabel() for ax in fig.axes] + [ax.get_xlabel() for ax in fig.axes]


def _write_metrics(path, returns, steps_per_episode=200):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["episode", "env_steps", "minutes", "return", "task"])
        for i, r in enumerate(returns):
            w.writerow([i + 1, (i + 1) * steps_per_episode, (i + 1) * 10 / 60, r, "walk"])


def test_learning_curves_mean_and_spread_over_seeds(tmp_path):
    seeds = [np.linspace(0, 1, 20) + off for off in (-0.1, 0.0, 0.1)]
    paths = []
    for k, r in enumerate(seeds):
        paths.append(tmp_path / f"seed{k}.csv")
        _write_metrics(paths[-1], r)
    fig = plots.learning_curves({"TD3 walk": paths}, x="env_steps")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    line = ax.get_lines()[0]
    np.testing.assert_allclose(np.interp([200, 4000], line.get_xdata(), line.get_ydata()), [0.0, 1.0], atol=1e-9)
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    np.testing.assert_allclose(band.max() - band.min(), 1.0 + 2 * np.std([-0.1, 0, 0.1]), atol=1e-6)
    assert ax.get_xlabel() == "environment steps" and "return" in ax.get_ylabel()
    assert "3 seeds" in ax.get_legend().get_texts()[0].get_text()
    fig.savefig(tmp_path / "curves.png", dpi=40)  # renders headless
    with pytest.raises(ValueError, match="no column"):
        plots.learning_curves(paths[0], x="wallclock")


def test_episode_plots_label_their_units(scripted_log, tmp_path):
    figs = {
        "joints": plots.joint_trajectories(scripted_log),
        "velocity": plots.velocity_estimate(scripted_log),
        "tracking": plots.tracking_quality(scripted_log),
        "temperature": plots.servo_temperatures(scripted_log),
    }
    units = {"joints": "(deg)", "velocity": "(m/s)", "tracking": "(mm)", "temperature": "(deg C)"}
    for name, fig in figs.items():
        assert isinstance(fig, Figure)
        labels = " ".join(_labels(fig))
        assert units[name] in labels and "time (s)" in labels, name
        fig.savefig(tmp_path / f"{name}.png", dpi=40)
    # the joint panels draw measured and set-point in degrees
    ax = figs["joints"].axes[4]  # row 0: the hips, row 1: the ankles; fl_ankle first
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), np.rad2deg(scripted_log.joint_pos[:, 1]))
    # 2 mm of height error in the scripted estimate, and the lost-tag share in the title
    err = figs["tracking"].axes[2].get_lines()[0].get_ydata()
    np.testing.assert_allclose(err, 2.0, atol=1e-9)
    assert "8.2%" in figs["tracking"].axes[2].get_title()
    # the AX-12A shutdown limit is drawn
    assert any("limit" in t.get_text() for t in figs["temperature"].axes[0].get_legend().get_texts())


def test_plots_refuse_logs_without_the_data(scripted_log):
    from dataclasses import replace

    bare = replace(scripted_log, observation=None, temperature=None)
    with pytest.raises(ValueError, match="no observation"):
        plots.velocity_estimate(bare)
    with pytest.raises(ValueError, match="no servo temperatures"):
        plots.servo_temperatures(bare)
