"""The ideal simulator with online adaptation of b_A (``controller.adaptation = rls|kalman``).

The estimate of b_H and the schedule of b_A live in the compiled guidance node
(:func:`aeroguide.runtime.step.node_step` calls :func:`aeroguide.runtime.adaptation.adapt`),
and the controller that flies is the one that is simulated: there is no second copy of the
estimator in the ideal kernel. So :func:`aeroguide.sim.simulate` runs a scenario with
adaptation in the realistic loop (:func:`aeroguide.sim.realistic.simulate_realistic`) with
the scenario's human as the paper's passive mass–damper and :meth:`Realism.ideal()
<aeroguide.realism.Realism.ideal>`. "Ideal" then means:

- **sensing**: the node receives the exact cable force, handle position and vehicle
  odometry of every physics step, without latency, bias or noise, and the exact handle
  velocity v_H at every control tick (estimator ``"measured"``), so the estimator of b_H
  sees the model's own regressor (:mod:`aeroguide.runtime.adaptation`);
- **tracking**: the vehicle is on the node's admittance reference (``Tracking(mode=
  "ideal")``), the robot of ``eqn:admittance``;
- **control**: the node's hold semantics, as on a flight: the law, the force and u_A are
  sampled at each set-point (``sim.control_dt``) and held, the node integrates the
  admittance reference and its output limits apply, and it is IDLE until every stream has
  delivered (the first physics step). For a passive human without adaptation this loop gives
  the ideal kernel's metrics to ~1e-3 (``tests/sim/test_realistic.py``).

A human who changes (``human.b_h_steps``) is the realistic loop's, b_H from the first
physics step ``t_k ≥ t_i``. The result is the realistic loop's
:class:`~aeroguide.sim.response.SimResult` (``is_realistic``; ``realism`` ideal): the
adaptation metrics and signals of :mod:`aeroguide.sim.adaptation_result`.
"""

from __future__ import annotations

import numpy as np

from aeroguide.params import Scenario
from aeroguide.sim.response import SimResult

__all__ = ["simulate_adaptive"]


def simulate_adaptive(
    scenario: Scenario,
    x0: np.ndarray | None = None,
    *,
    trajectory: bool = True,
    allow_unstable: bool = False,
    allow_coarse_step: bool = False,
) -> SimResult:
    """One run of ``scenario`` (``controller.adaptation`` not ``"none"``) on the guidance node
    with ideal sensing and tracking (module notes); arguments as :func:`aeroguide.sim.simulate`.

    Raises
    ------
    ValueError
        ``x0`` given (the node starts from the scenario's initial state).
    aeroguide.sim.UnstableScenarioError, aeroguide.sim.CoarseStepError
        As :func:`aeroguide.sim.realistic.simulate_realistic` (every b_H of the steps, at the
        fallback b_A).

    Examples
    --------
    >>> from aeroguide import Scenario, simulate
    >>> s = Scenario().with_updates({"controller.law": "gamma_h", "robot.b_a": 60.0,
    ...     "controller.adaptation": "rls", "sim.duration": 2.0, "sim.control_dt": 0.01})
    >>> res = simulate(s)
    >>> res.realism.sensing.is_ideal, "b_h_est" in res.estimates, "b_a_final" in res.metrics
    (True, True, True)
    """
    if x0 is not None:
        raise ValueError(
            f"x0 is not available with controller.adaptation = "
            f"{scenario.controller.adaptation!r} (the guidance node starts from the "
            "scenario's initial state: set initial.*)"
        )
    from aeroguide.realism import Realism
    from aeroguide.sim.realistic import simulate_realistic

    return simulate_realistic(
        scenario, None, Realism.ideal(), record_every=scenario.sim.record_every,
        trajectory=trajectory, allow_unstable=allow_unstable,
        allow_coarse_step=allow_coarse_step,
    )  # fmt: skip
