"""The Foxglove layout that opens the live view (and a bag's Foxglove channels):
``docs/foxglove/aeroguide.json``, built here with ``foxglove.layouts``.

Left: the 3-D scene (``/aeroguide/scene`` in the ``world`` frame, a ground grid). Right, top
to bottom: the planar forces (felt, desired, error) and the tension [N]; the speeds (human,
robot, the estimator's v_H) [m/s]; b_A [kg/s]; the cable's slack and the node's state; the node
diagnostics as raw messages.

Regenerate the shipped file (after changing this module)::

    python -c "from aeroguide.io.foxglove.layout import layout_json; print(layout_json())" \\
        > docs/foxglove/aeroguide.json

Examples
--------
>>> import json
>>> json.loads(layout_json())["version"]
1
"""

from __future__ import annotations

import json
from typing import Any

from aeroguide.io.foxglove.live import TOPICS

__all__ = ["layout", "layout_json"]

_SIG = TOPICS["signals"]


def _plot(title: str, unit: str, series: list[tuple[str, str, str]]) -> Any:
    import foxglove.layouts as fl

    return fl.PlotPanel(
        title=title,
        config=fl.PlotConfig(
            paths=[
                fl.PlotSeries(value=f"{_SIG}.{field}", label=label, color=color)
                for field, label, color in series
            ],
            y_axis_label=unit,
            show_legend=True,
            legend_display="top",
            is_synced=True,
        ),
    )


def layout() -> Any:
    """The live view's :class:`foxglove.layouts.Layout`."""
    import foxglove.layouts as fl

    scene = fl.ThreeDeePanel(
        title="aeroguide: human, cable, drone",
        config=fl.ThreeDeeConfig(
            fixed_frame="world",
            follow_tf="world",
            topics={TOPICS["scene"]: fl.BaseRendererSceneUpdateTopicSettings(visible=True)},
            layers={
                "grid": fl.BaseRendererGridLayerSettings(frame_id="world", size=20, divisions=20)
            },
            camera_state=fl.ThreeDeeCameraState(
                distance=8.0, phi=60.0, theta_offset=45.0, perspective=True
            ),
        ),
    )
    forces = _plot("planar forces and tension", "force [N]", [
        ("felt_force", "felt ‖f_c,xy‖", "#009E73"), ("gamma_xy", "desired ‖γ_xy‖", "#D55E00"),
        ("force_error", "error ‖γ_xy − f_c,xy‖", "#CC79A7"), ("tension", "tension", "#0072B2"),
    ])  # fmt: skip
    speeds = _plot("speeds", "speed [m/s]", [
        ("human_speed", "human ‖v_H,xy‖", "#0072B2"), ("robot_speed", "robot ‖v_R‖", "#E69F00"),
        ("v_h_est_x", "estimated v_H,x", "#56B4E9"),
    ])  # fmt: skip
    b_a = _plot("admittance damping", "b_A [kg/s]", [("b_a", "b_A", "#000000")])
    states = fl.StateTransitionsPanel(
        title="slack and node state",
        config=fl.StateTransitionsConfig(paths=[
            fl.StateTransitionsSeries(value=f"{_SIG}.slack", label="cable slack (1)"),
            fl.StateTransitionsSeries(value=f"{_SIG}.node_state", label="node state"),
        ]),
    )  # fmt: skip
    diagnostics = fl.RawMessagesPanel(
        title="node diagnostics", config=fl.RawMessagesConfig(topic_path=TOPICS["diagnostics"])
    )
    right = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=3, content=forces), fl.SplitItem(proportion=3, content=speeds),
        fl.SplitItem(proportion=1.5, content=b_a), fl.SplitItem(proportion=1.5, content=states),
        fl.SplitItem(proportion=2, content=diagnostics),
    ])  # fmt: skip
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=scene), fl.SplitItem(proportion=2, content=right),
    ]))  # fmt: skip


def layout_json() -> str:
    """The layout as indented JSON (the content of ``docs/foxglove/aeroguide.json``)."""
    return json.dumps(json.loads(layout().to_json()), indent=2, ensure_ascii=False)
