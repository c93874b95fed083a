r"""One look for every figure: the laws' colours and line styles, and axis labels with units.

The laws are told apart by colour *and* line style, in the colour-blind-safe palette of Okabe
and Ito (2008): Γ vermillion and dashed, Γ_H blue and solid. Axis labels of swept settings and
metrics carry their SI unit, read from the parameters' own field descriptions (``"... [kg/s]"``)
and from :data:`METRIC_LABELS`, so a new setting gets its unit without touching this module.

Examples
--------
>>> setting_label("human.b_h")
'$b_H$ (human.b_h) [kg/s]'
>>> print(metric_label("cable_force_planar_mean"))
mean felt planar force $\Vert f_{c,xy}\Vert$ [N]
>>> LAW_STYLE["gamma"]["ls"], LAW_STYLE["gamma_h"]["ls"]
('--', '-')
"""

from __future__ import annotations

import re
from typing import Any

from aeroguide.metrics_table import METRICS

__all__ = [
    "LAW_STYLE",
    "METRIC_LABELS",
    "OKABE_ITO",
    "metric_label",
    "setting_label",
    "setting_unit",
]

OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky": "#56B4E9",
    "green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "purple": "#CC79A7",
}
"""The colour-blind-safe palette of Okabe & Ito (2008)."""

LAW_STYLE: dict[str, dict[str, Any]] = {
    "gamma": {"color": OKABE_ITO["vermillion"], "ls": "--", "marker": "s"},
    "gamma_h": {"color": OKABE_ITO["blue"], "ls": "-", "marker": "o"},
}
"""Matplotlib style of each guidance law: ``color``, line style ``ls`` and ``marker``."""

METRIC_LABELS = {
    name: (label, "-" if METRICS[name].unit == "1" else METRICS[name].unit)
    for name, label in {
        "human_speed_mean": r"mean human speed $\Vert v_{H,xy}\Vert$",
        "human_speed_std": r"std of human speed $\Vert v_{H,xy}\Vert$",
        "cable_force_planar_mean": r"mean felt planar force $\Vert f_{c,xy}\Vert$",
        "force_error_mean": r"mean force error $\Vert\gamma_{xy}-f_{c,xy}\Vert$",
        "force_error_std": r"std of force error $\Vert\gamma_{xy}-f_{c,xy}\Vert$",
        "slack_fraction": "slack time share",
        "near_zero_force_fraction": "near-zero felt force time share",
        "stop_and_go_cycles": "stop-and-go cycles",
        "tracking_error_mean": "mean tracking error",
        "velocity_estimate_rmse": "velocity estimate RMSE",
        "gate_stops": "subject's gate stops",
    }.items()
}
"""Readable name and unit (from :data:`aeroguide.metrics_table.METRICS`) of each metric;
``"-"`` marks a dimensionless share or count."""

_SYMBOLS = {
    "human.b_h": "$b_H$",
    "human.m_h": "$m_H$",
    "robot.b_a": "$b_A$",
    "robot.M_a": "$M_A$",
    "cable.k_c": "$k_c$",
    "cable.l_c": r"$\bar l_c$",
    "controller.k_h": "$k_H$",
    "controller.f_z": "$f_z$",
    "controller.gamma_max": r"$\Vert\gamma_{xy}\Vert_{\max}$",
}

_UNIT = re.compile(r"\[([^\]]+)\]")


def setting_unit(key: str) -> str | None:
    """The unit of a dotted scenario setting, from its field description, or ``None``.

    Examples
    --------
    >>> setting_unit("cable.k_c"), setting_unit("controller.law")
    ('N/m', None)
    >>> setting_unit("realism.sensing.force.latency")
    's'
    """
    from aeroguide.params import Scenario

    model: Any = Scenario
    parts = key.split(".")
    if parts[0] == "realism":  # the scenario file's [realism] section
        from aeroguide.realism.settings import RealismSettings

        model, parts = RealismSettings, parts[1:]
    field = None
    for part in parts:
        fields = getattr(model, "model_fields", None)
        if not fields or part not in fields:
            return None
        field = fields[part]
        model = field.annotation
    match = _UNIT.search((field.description or "") if field is not None else "")
    return match.group(1) if match else None


def setting_label(key: str) -> str:
    """Axis label of a swept setting: symbol, dotted key and unit where known."""
    unit = setting_unit(key)
    symbol = _SYMBOLS.get(key)
    name = f"{symbol} ({key})" if symbol else key
    return f"{name} [{unit}]" if unit else name


def metric_label(metric: str) -> str:
    """Axis or colour-bar label of a metric with its unit (the raw name if unknown)."""
    name, unit = METRIC_LABELS.get(metric, (metric, ""))
    return f"{name} [{unit}]" if unit else name
