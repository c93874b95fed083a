"""Goal sequencing: a list of human goals visited in order, switching on arrival.

As in the guiding task of the T-RO paper, the robot steers the human through intermediate
goals; the next goal is taken when the human's planar distance to the current one falls below
``reference.arrival_radius``. The last goal is kept (regulation, Theorem ``thm:stability``).
"""

from __future__ import annotations

import numpy as np

from aeroguide._jit import inner


@inner
def advance_goal(p_x, p_y, goal_x, goal_y, index, last, radius):
    """Index of the goal to track after checking arrival at goal ``index``.

    Parameters
    ----------
    p_x, p_y : float
        Planar human position [m].
    goal_x, goal_y : float
        Planar position of the current goal [m].
    index, last : int
        Current goal index and index of the final goal.
    radius : float
        Arrival radius [m].

    Returns
    -------
    int
        ``index + 1`` if the human is within ``radius`` of a goal that is not the last one,
        else ``index``.

    Examples
    --------
    >>> advance_goal(0.9, 0.0, 1.0, 0.0, 0, 1, 0.25)
    1
    >>> advance_goal(0.0, 0.0, 1.0, 0.0, 0, 1, 0.25), advance_goal(0.9, 0.0, 1.0, 0.0, 1, 1, 0.25)
    (0, 1)
    """
    dx = p_x - goal_x
    dy = p_y - goal_y
    arrived = (dx * dx + dy * dy < radius * radius) & (index < last)
    return index + int(arrived)


def goals_array(goals) -> np.ndarray:
    """Goals as a C-contiguous float array of shape (n, 3)."""
    return np.ascontiguousarray(np.asarray(goals, dtype=float).reshape(-1, 3))
