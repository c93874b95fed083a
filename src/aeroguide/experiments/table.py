"""Table I of the paper (``tab:damping_summary``) regenerated from a reproduction config.

Columns: the instructed average walking speed v̄_H [m/s], the human damping
``b_H ≈ ‖γ_xy‖ / v̄_H`` [kg/s] (:func:`aeroguide.analysis.theory.damping_from_speed`), the
stability limit ``4 b_H`` of Theorem ``thm:stability:velFeedback:diagonalDamping`` [kg/s] and
the admittance damping b_A used for Γ_H [kg/s], plus whether b_A respects the limit.

Examples
--------
>>> from aeroguide.experiments.reproduce import ReproduceConfig
>>> rows = table1_rows(ReproduceConfig())
>>> [(r["v_mean"], r["b_h"], r["four_b_h"], r["b_a"]) for r in rows]
[(0.075, 40.0, 160.0, 180.0), (0.1, 30.0, 120.0, 100.0), (0.2, 15.0, 60.0, 60.0)]
>>> print(table1_markdown(rows).splitlines()[2])
| 0.075 | 40 | 160 | 180 | no |
"""

from __future__ import annotations

import csv
import io

from aeroguide.analysis.theory import damping_from_speed

__all__ = ["TABLE1_COLUMNS", "b_a_limits", "table1_csv", "table1_markdown", "table1_rows"]

TABLE1_COLUMNS = ("v_mean", "b_h", "four_b_h", "b_a", "b_a_below_limit")
"""Columns of ``table1.csv``."""


def table1_rows(config) -> list[dict]:
    """Rows of Table I for a :class:`~aeroguide.experiments.reproduce.ReproduceConfig`."""
    rows = []
    for v, b_a in zip(config.speeds, config.b_a_gamma_h, strict=True):
        b_h = round(float(damping_from_speed(config.gamma_xy, v)), 9)
        rows.append(
            {
                "v_mean": float(v),
                "b_h": b_h,
                "four_b_h": round(4.0 * b_h, 9),
                "b_a": float(b_a),
                "b_a_below_limit": bool(b_a < 4.0 * b_h),
            }
        )
    return rows


def b_a_limits(config) -> dict[float, tuple[float, float]]:
    """``speed -> (b_A of Γ_H, 4 b_H)`` [kg/s] of Table I (the argument ``b_a_limit`` of
    :func:`aeroguide.experiments.claims.evaluate_claims`)."""
    return {r["v_mean"]: (r["b_a"], r["four_b_h"]) for r in table1_rows(config)}


def table1_csv(rows: list[dict]) -> str:
    """``table1.csv`` text (header and one line per speed)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=TABLE1_COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()


def table1_markdown(rows: list[dict]) -> str:
    """Markdown table: v̄_H, b_H, 4·b_H, b_A and whether b_A < 4 b_H."""
    lines = [
        "| v̄_H [m/s] | b_H [kg/s] | 4·b_H [kg/s] | b_A (Γ_H) [kg/s] | b_A < 4·b_H |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['v_mean']:g} | {r['b_h']:g} | {r['four_b_h']:g} | {r['b_a']:g} | "
            f"{'yes' if r['b_a_below_limit'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"
