"""The names of the files ``aeroguide reproduce`` writes (:func:`aeroguide.experiments.report.
write_outputs`), in a module of their own so that the command can check its output folder
before importing the simulator and matplotlib."""

from __future__ import annotations

__all__ = ["FIGURES", "TEXTS", "output_names"]

FIGURES = {
    "damping": "figures/damping.png",
    "time_force_vel": "figures/time_force_vel.png",
    "all_force_vel": "figures/all_force_vel.png",
    "animation": "figures/top_view.gif",
}
TEXTS = {
    "table1_csv": "table1.csv",
    "table1_md": "table1.md",
    "results": "results.json",
    "summary": "summary.json",
    "report": "report.md",
}


def output_names(animation: bool = True) -> dict[str, str]:
    """Key to relative file name of every file ``write_outputs`` writes, in writing order
    (``report.md`` last).

    Examples
    --------
    >>> list(output_names(animation=False).values())[-2:]
    ['summary.json', 'report.md']
    """
    figures = {k: v for k, v in FIGURES.items() if animation or k != "animation"}
    return {**figures, **TEXTS}
