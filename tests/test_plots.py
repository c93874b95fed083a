"""Run overview and sweep figures: panels, plotted data, slack shading, rendering without a
display."""

from __future__ import annotations

import io
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure

from aeroguide.params import Scenario
from aeroguide.plots import _spans, plot_run, plot_sweep
from aeroguide.sim import simulate


@pytest.fixture(scope="module")
def result():
    return simulate(Scenario().with_updates({"sim.duration": 3.0}))


@pytest.fixture(scope="module")
def slack_result():
    # The robot starts 1.0 m above the human, below the rest length l̄_c = 1.5 m: the cable is
    # slack (zero tension, eqn:cableForce) until the robot has climbed.
    return simulate(Scenario().with_updates({"sim.duration": 3.0, "initial.p_r": [0.0, 0.0, 1.0]}))


def test_returns_a_figure_with_four_panels(result):
    fig = plot_run(result)
    assert isinstance(fig, Figure)
    assert [ax.get_title() for ax in fig.axes] == [
        "top view",
        "planar guidance force",
        "human speed",
        "cable tension",
    ]
    for ax in fig.axes:
        assert "[" in ax.get_xlabel() and "[" in ax.get_ylabel()  # units on every axis


def test_renders_png_with_mathtext(result):
    buf = io.BytesIO()
    plot_run(result).savefig(buf, format="png")  # draws every mathtext label
    assert buf.getvalue()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_pyplot_state(result):
    before = "matplotlib.pyplot" in sys.modules
    plot_run(result)
    if before:
        import matplotlib.pyplot as plt

        assert plt.get_fignums() == []
    else:
        assert "matplotlib.pyplot" not in sys.modules


def _line(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return np.asarray(line.get_xdata()), np.asarray(line.get_ydata())


def test_panels_show_the_result(result):
    ax_top, ax_f, ax_v, ax_t = plot_run(result).axes
    x, y = _line(ax_top, r"human $\mathbf{p}_H$")
    np.testing.assert_array_equal(x, result.p_h[:, 0])
    np.testing.assert_array_equal(y, result.p_h[:, 1])
    _, felt = _line(ax_f, r"felt $\Vert\mathbf{f}_{c,xy}\Vert$")
    np.testing.assert_allclose(felt, np.hypot(result.f_c[:, 0], result.f_c[:, 1]))
    _, desired = _line(ax_f, r"desired $\Vert\gamma_{xy}\Vert$")
    assert desired.max() <= result.scenario.controller.gamma_max + 1e-12
    _, speed = _line(ax_v, r"$\Vert\mathbf{v}_{H,xy}\Vert$")
    np.testing.assert_allclose(speed, np.hypot(result.v_h[:, 0], result.v_h[:, 1]))
    _, tension = _line(ax_t, r"tension $t_c$")
    np.testing.assert_array_equal(tension, result.tension)
    gx, gy = _line(ax_top, r"goals $\mathbf{p}_H^r$")
    assert (gx[-1], gy[-1]) == result.scenario.reference.p_h[:2]


def test_slack_is_shaded(result, slack_result):
    assert slack_result.slack.any() and not slack_result.slack.all()
    ax_t = plot_run(slack_result).axes[3]
    labels = [h.get_label() for h in ax_t.get_legend().legend_handles]
    assert "slack" in labels
    assert "slack" not in [
        h.get_label() for h in plot_run(result).axes[3].get_legend().legend_handles
    ]


def test_long_runs_are_decimated():
    res = simulate(Scenario().with_updates({"sim.duration": 12.0}))  # 12001 samples
    t, felt = _line(plot_run(res).axes[1], r"felt $\Vert\mathbf{f}_{c,xy}\Vert$")
    assert felt.size <= 5001 and t[0] == 0.0 and t[-1] == res.t[-1]
    np.testing.assert_allclose(felt[-1], np.hypot(*res.f_c[-1, :2]))


@pytest.mark.parametrize(
    ("mask", "spans"),
    [
        ([0, 1, 1, 0, 1], [(1, 2), (4, 4)]),
        ([1, 1, 1], [(0, 2)]),
        ([0, 0], []),
        ([], []),
    ],
)
def test_spans(mask, spans):
    assert _spans(np.array(mask, dtype=bool)) == spans


def test_predicted_steady_state_lines(result):
    """Dotted lines at ‖f_c,xy‖ and ‖v*‖ of thm:stability:posCtrlSat (Γ, default gains):
    ‖f_c,xy‖ = 3 − 13·3/43 N, ‖v*‖ = 3/43 m/s (eqn:cableForce_posCtrlSat)."""
    from types import SimpleNamespace

    ss = SimpleNamespace(
        felt_force_planar=3 - 13 * 3 / 43, human_speed=3 / 43, theorem="thm:stability:posCtrlSat"
    )
    _, ax_f, ax_v, _ = plot_run(result, steady_state=ss).axes
    label = "predicted (thm:stability:posCtrlSat)"
    assert _line(ax_f, label)[1][0] == pytest.approx(ss.felt_force_planar)
    assert _line(ax_v, label)[1][0] == pytest.approx(ss.human_speed)


def _rows(axes):
    """Rows as Sweep.rows() gives them, with a made-up metric and prediction."""
    import itertools

    keys = list(axes)
    rows = []
    for values in itertools.product(*axes.values()):
        row = dict(zip(keys, values, strict=True))
        x = float(row.get("human.b_h", 1.0)) * float(row.get("robot.b_a", 1.0))
        row["cable_force_planar_mean"] = x
        row["predicted_cable_force_planar_mean"] = 2 * x
        rows.append(row)
    return rows


def test_sweep_over_one_numeric_axis_draws_simulated_and_predicted_curves():
    axes = {"human.b_h": [30.0, 10.0, 20.0], "controller.law": ["gamma", "gamma_h"]}
    fig = plot_sweep(_rows(axes), axes)
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert len(lines) == 4  # simulated and predicted, per law
    np.testing.assert_array_equal(lines[0].get_xdata(), [10.0, 20.0, 30.0])  # sorted
    np.testing.assert_array_equal(lines[0].get_ydata(), [10.0, 20.0, 30.0])
    np.testing.assert_array_equal(lines[1].get_ydata(), [20.0, 40.0, 60.0])
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[0] == r"controller.law=$\Gamma$ simulated"


def test_sweep_over_two_numeric_axes_draws_one_heat_map_per_law():
    axes = {"human.b_h": [10.0, 20.0], "robot.b_a": [1.0, 2.0, 3.0], "controller.law": ["gamma"]}
    fig = plot_sweep(_rows(axes), axes)
    heat = fig.axes[0]
    z = heat.collections[0].get_array().reshape(3, 2)  # rows: b_a, columns: b_h
    np.testing.assert_array_equal(z, [[10.0, 20.0], [20.0, 40.0], [30.0, 60.0]])
    assert heat.get_xlabel() == "$b_H$ (human.b_h) [kg/s]"
    assert heat.get_ylabel() == "$b_A$ (robot.b_a) [kg/s]"
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    assert buf.getvalue()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("axes", "metric", "match"),
    [
        ({"controller.law": ["gamma", "gamma_h"]}, None, "one or two numeric axes"),
        ({"human.b_h": [1.0, 2.0], "robot.b_a": [1.0, 2.0], "cable.k_c": [1.0, 2.0]}, None,
         r"several values; got 3 \(human\.b_h"),
        ({"human.b_h": [1.0, 2.0]}, "felt", "plot metric 'felt'"),
        ({"human.b_h": [1.0, 2.0], "name": list("abcdefg")}, None, "at most 6 combinations"),
    ],
)  # fmt: skip
def test_sweep_plots_refuse_what_they_cannot_show(axes, metric, match):
    with pytest.raises(ValueError, match=match):
        plot_sweep(_rows(axes), axes, metric or "cable_force_planar_mean")
