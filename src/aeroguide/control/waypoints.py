"""Goal sequencing: a list of human goals visited in order, switching on arrival.

As in the guiding task of the T-RO paper, the robot steers the human through intermediate
goals; the next goal is taken when the human's planar distance to the current one falls below
``reference.arrival_radius``. The last goal is kept (regulation, Theorem ``thm:stability``).
"""

from __future__ import annotations

import numpy as np

from aeroguide._jit import inner


@inner
def advance_goal(x, goals, index, radius):
    """Index of the goal to track after checking arrival at ``goals[index]``.

    Parameters
    ----------
    x : array, shape (≥ 2,)
        State or human position; ``x[0:2]`` is the planar human position [m].
    goals : array, shape (n, 3)
        Goals in visiting order [m].
    index : int
        Current goal index.
    radius : float
        Arrival radius [m].

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> goals = np.array([[1.0, 0, 0], [2.0, 0, 0]])
    >>> advance_goal(np.array([0.9, 0.0, 0.0]), goals, 0, 0.25)
    1
    >>> advance_goal(np.array([0.0, 0.0, 0.0]), goals, 0, 0.25)
    0
    """
    if index + 1 < goals.shape[0]:
        dx = x[0] - goals[index, 0]
        dy = x[1] - goals[index, 1]
        if dx * dx + dy * dy < radius * radius:
            return index + 1
    return index


def goals_array(goals) -> np.ndarray:
    """Goals as a C-contiguous float array of shape (n, 3)."""
    return np.ascontiguousarray(np.asarray(goals, dtype=float).reshape(-1, 3))
