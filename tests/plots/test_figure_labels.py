"""Every figure aeroguide writes, rendered and read back as a reviewer would: a unit on every
axis and colour bar, Γ and Γ_H told apart by colour *and* line style, shared y-scales where the
figure compares, and no legend on top of data."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex

from aeroguide.experiments import figures as F
from aeroguide.experiments.reproduce import ReproduceConfig, run_reproduction
from aeroguide.params import Scenario
from aeroguide.plots import LAW_LABELS, plot_run, plot_sweep
from aeroguide.plots.style import LAW_STYLE, OKABE_ITO, metric_label, setting_label
from aeroguide.sim import simulate
from aeroguide.sim.result import METRIC_NAMES

UNIT = re.compile(r"\[[^\]]+\]")


@pytest.fixture(scope="module")
def rep():
    return run_reproduction(
        ReproduceConfig().with_updates({"duration": 6.0, "window": 3.0, "n_subjects": 2})
    )


def _sweep_rows(axes):
    import itertools

    rows = []
    for values in itertools.product(*axes.values()):
        row = dict(zip(axes, values, strict=True))
        row["cable_force_planar_mean"] = float(row["human.b_h"]) / float(row.get("robot.b_a", 1))
        rows.append(row)
    return rows


ADAPTIVE = Scenario().with_updates(
    {"controller.law": "gamma_h", "controller.adaptation": "rls", "robot.b_a": 60.0,
     "human.b_h": 40.0, "human.b_h_steps": [[4.0, 15.0], [8.0, 30.0]], "sim.duration": 12.0,
     "sim.control_dt": 0.01, "initial.v_h": [0.1, 0.0, 0.0], "reference.p_h": [50.0, 0.0, 0.0]}
)  # fmt: skip


def _figures(rep):
    run = simulate(Scenario().with_updates({"sim.duration": 2.0}))
    steps = ADAPTIVE.with_updates({"controller.adaptation": "none", "robot.b_a": 40.0})
    one = {"human.b_h": [10.0, 20.0, 30.0], "controller.law": ["gamma", "gamma_h"]}
    two = {"human.b_h": [10.0, 20.0], "robot.b_a": [5.0, 10.0], "controller.law": ["gamma"]}
    return {
        "trajectory.png": plot_run(run),
        "trajectory.png (adaptation)": plot_run(simulate(ADAPTIVE)),
        "trajectory.png (b_H steps)": plot_run(simulate(steps)),
        "sweep.png (one axis)": plot_sweep(_sweep_rows(one), one),
        "sweep.png (two axes)": plot_sweep(_sweep_rows(two), two),
        "damping.png": F.fig_damping(rep.config),
        "time_force_vel.png": F.fig_time_force_vel(rep),
        "all_force_vel.png": F.fig_all_force_vel(rep),
    }


@pytest.fixture(scope="module")
def figures(rep):
    figs = _figures(rep)
    for fig in figs.values():
        FigureCanvasAgg(fig).draw()  # lays out and draws every label (mathtext too)
        fig.savefig(io.BytesIO(), format="png")
    return figs


def _is_colorbar(ax) -> bool:
    return hasattr(ax, "_colorbar")


def test_every_axis_and_colour_bar_has_a_unit(figures):
    for name, fig in figures.items():
        for ax in fig.axes:
            if _is_colorbar(ax):
                label = ax.get_ylabel() or ax.get_xlabel()
                assert UNIT.search(label), (name, "colour bar", label)
                continue
            # one label per shared row or column is enough
            xlabels = [a.get_xlabel() for a in ax.get_shared_x_axes().get_siblings(ax)]
            ylabels = [a.get_ylabel() for a in ax.get_shared_y_axes().get_siblings(ax)]
            assert any(UNIT.search(x) for x in xlabels), (name, ax.get_title(), xlabels)
            assert any(UNIT.search(y) for y in ylabels), (name, ax.get_title(), ylabels)


def test_laws_differ_in_colour_and_line_style(figures):
    fig = figures["time_force_vel.png"]
    for ax in fig.axes:
        styles = {}
        for line in ax.get_lines():
            for law, label in LAW_LABELS.items():
                if line.get_label().startswith(label + " "):
                    styles[law] = (to_hex(line.get_color()), line.get_linestyle())
        assert set(styles) == {"gamma", "gamma_h"}, ax.get_title()
        (c1, ls1), (c2, ls2) = styles["gamma"], styles["gamma_h"]
        assert c1 != c2 and ls1 != ls2
    palette = set(OKABE_ITO.values())
    assert all(to_hex(s["color"]).upper() in palette for s in LAW_STYLE.values())


def test_time_force_vel_rows_share_their_scale(figures):
    axes = np.array(figures["time_force_vel.png"].axes).reshape(2, -1)
    for row in axes:
        assert len({ax.get_ylim() for ax in row}) == 1
        top = max(np.nanmax(ln.get_ydata()) for ax in row for ln in ax.get_lines())
        assert row[0].get_ylim()[1] >= top  # the shared scale fits every column


def test_two_axis_sweep_has_one_colour_scale(rep):
    axes = {"human.b_h": [10.0, 20.0], "robot.b_a": [5.0, 10.0], "controller.law": ["gamma",
            "gamma_h"]}  # fmt: skip
    fig = plot_sweep(_sweep_rows(axes), axes)
    meshes = [ax.collections[0] for ax in fig.axes if not _is_colorbar(ax)]
    assert len(meshes) == 2 and len({m.get_clim() for m in meshes}) == 1
    assert next(ax for ax in fig.axes if _is_colorbar(ax)).get_ylabel() == metric_label(
        "cable_force_planar_mean"
    )


def _data_points(ax):
    pts = []
    for line in ax.get_lines():
        xy = np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float)
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if xy.size:
            pts.append(ax.transData.transform(xy))
    return np.vstack(pts) if pts else np.empty((0, 2))


def test_legends_do_not_cover_data(figures):
    for name in ("time_force_vel.png", "all_force_vel.png", "damping.png", "sweep.png (one axis)"):
        fig = figures[name]
        renderer = fig.canvas.get_renderer()
        legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
        assert legends, name
        for legend in legends:
            box = legend.get_window_extent(renderer)
            for ax in fig.axes:
                pts = _data_points(ax)
                inside = (
                    (pts[:, 0] > box.x0) & (pts[:, 0] < box.x1)
                    & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1)
                )  # fmt: skip
                assert not inside.any(), (name, ax.get_title(), int(inside.sum()))


def test_adaptation_panels_show_estimate_band_and_bound_without_covering_them(figures):
    """The two panels under a run with b_H steps / adaptation: the true b_H, b̂_H with its
    band, b_A against Theorem 5's bound 4 b_H; their legends cover none of their data."""
    for name, want_h, want_a in (
        ("trajectory.png (adaptation)", {"true $b_H$", r"estimate $\hat b_H$",
         r"$\hat b_H \pm 2\,\sigma$"}, {"adapted $b_A$", "fallback $b_A$"}),
        ("trajectory.png (b_H steps)", {"true $b_H$"}, {"fixed $b_A$ (robot.b_a)"}),
    ):  # fmt: skip
        fig = figures[name]
        ax_h, ax_a = fig.axes[4], fig.axes[5]
        assert (ax_h.get_title(), ax_a.get_title()) == ("human damping", "robot damping")
        labels = [set(ax.get_legend_handles_labels()[1]) for ax in (ax_h, ax_a)]
        assert want_h <= labels[0] and want_a | {"Theorem 5 bound $4 b_H$"} <= labels[1], labels
        assert "$b_H$ step" in labels[0] & labels[1]
        renderer = fig.canvas.get_renderer()
        for ax in (ax_h, ax_a):
            box = ax.get_legend().get_window_extent(renderer)
            pts = _data_points(ax)
            pts = pts[pts[:, 0] < ax.transData.transform((ax.get_xlim()[1], 0))[0] - 1]
            inside = (pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (
                pts[:, 1] < box.y1)  # fmt: skip
            assert not inside.any(), (name, ax.get_title(), int(inside.sum()))
    assert "$b_H$ = 40 → 15 → 30 kg/s" in fig.get_suptitle()


def test_every_metric_and_gain_has_a_unit():
    for metric in METRIC_NAMES:
        assert UNIT.search(metric_label(metric)), metric
    for key in ("human.b_h", "robot.b_a", "cable.k_c", "controller.f_z", "sim.dt"):
        assert UNIT.search(setting_label(key)), key
    assert setting_label("controller.law") == "controller.law"  # no unit invented
