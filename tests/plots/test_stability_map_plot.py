"""The stability map's figure (aeroguide.plots.stability_map): cells end at the data, the
paper's bound is its closed form b_A = 4 b_H (thm:stability:velFeedback:diagonalDamping)."""

from __future__ import annotations

import numpy as np

from aeroguide import Scenario
from aeroguide.experiments.stability_map import stability_map
from aeroguide.plots.stability_map import cell_edges, paper_bound, plot_stability_map


def test_coarse_map_cells_stay_in_the_data_and_the_bound_is_analytic():
    b_h, b_a = [10.0, 35.0, 60.0], np.geomspace(2.0, 2000.0, 6).tolist()
    base = Scenario().with_updates({"controller.law": "gamma_h"})
    m = stability_map(
        base, {"human.b_h": b_h, "robot.b_a": b_a}, laws=["gamma", "gamma_h"], sim_points=0
    )
    fig = plot_stability_map(m)
    ax_g, ax_h = fig.axes[:2]
    assert ax_h.get_xlim() == (10.0, 60.0) and np.allclose(ax_h.get_ylim(), (2.0, 2000.0))
    # the drawn dashed line is b_A = 4 b_H over the b_H range, not a contour of the grid
    (line,) = [ln for ln in ax_h.get_lines() if ln.get_linestyle() == "--"]
    assert np.allclose(line.get_xdata(), [10.0, 60.0])
    assert np.allclose(line.get_ydata(), [40.0, 240.0])
    assert paper_bound(m, "gamma") is None and not ax_g.get_lines()
    # log axis: geometric midpoints; the first and last cell end at the first and last value
    e = cell_edges(np.array(b_a), log=True)
    assert e[0] == 2.0 and e[-1] == 2000.0
    assert np.allclose(e[1:-1], np.sqrt(np.array(b_a[1:]) * b_a[:-1]))
