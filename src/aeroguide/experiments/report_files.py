"""The names of the files ``aeroguide reproduce`` writes (:func:`aeroguide.experiments.report.
write_outputs`), in a module of their own so that the command can check its output folder
before importing the simulator and matplotlib."""

from __future__ import annotations

import importlib.util

__all__ = ["FIGURES", "POPULATION_FILES", "TEXTS", "output_names"]

FIGURES = {
    "damping": "figures/damping.png",
    "time_force_vel": "figures/time_force_vel.png",
    "all_force_vel": "figures/all_force_vel.png",
    "animation": "figures/top_side_view.gif",
    "animation_mp4": "figures/top_side_view.mp4",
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
    (``report.md`` last); the MP4 only where ``imageio-ffmpeg`` is installed.

    Examples
    --------
    >>> list(output_names(animation=False).values())[-2:]
    ['summary.json', 'report.md']
    """
    mp4 = importlib.util.find_spec("imageio_ffmpeg") is not None  # as plots.anim.mp4_available
    figures = {
        k: v
        for k, v in FIGURES.items()
        if (animation or not k.startswith("animation")) and (mp4 or k != "animation_mp4")
    }
    return {**figures, **TEXTS}


POPULATION_FILES = {
    "damping": "figures/damping.png",
    "population_metrics": "figures/population_metrics.png",
    "claim_shares": "figures/claim_shares.png",
    "table1_csv": "table1.csv",
    "table1_md": "table1.md",
    "results_csv": "results.csv",
    "subjects_csv": "subjects.csv",
    "summary": "summary.json",
    "report": "report.md",
}
"""Key to relative file name of every file a population study writes
(:func:`aeroguide.experiments.population_report.write_population_outputs`), in writing order."""
