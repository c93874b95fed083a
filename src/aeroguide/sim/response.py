"""The one result type of every simulator: a time vector and named signal groups.

In the spirit of python-control's ``TimeResponseData``, a :class:`SimResult` holds the sample
times ``t`` and the signals in named groups, each a :class:`Signals` (name → array, with its
unit and meaning from :data:`SIGNALS`):

================ ============================================================================
group            signals
================ ============================================================================
``states``       ideal: ``p_h, v_h, p_r, v_r`` (the paper's ``x``, :mod:`aeroguide.state`);
                 realistic: ``p_h, v_h`` (true handle), ``p_v, v_v`` (vehicle), ``p_ref,
                 v_ref`` (the node's admittance reference), ``extra_damping, target_speed,
                 cue_gate, force_rms`` (the subject)
``inputs``       ``u_a, gamma``; realistic also ``u_h`` (subject force)
``outputs``      ``f_c, tension`` (true cable), ``goal_index``; realistic also ``node_state``
``measurements`` realistic only: ``f_meas, p_h_meas, p_r_meas, v_r_meas`` as available to the
                 controller (``None`` for the ideal loop, which measures exactly)
``estimates``    realistic only: ``v_h_est`` (the v_H read by the law), ``est_status``
================ ============================================================================

Realistic runs also carry ``samples`` (:class:`~aeroguide.sim.realistic_result.SensorSamples`,
with ``keep_samples=True``): every sensor sample and control tick at its own rate, each with
its own time vector (:meth:`SensorSamples.sensors
<aeroguide.sim.realistic_result.SensorSamples.sensors>` gives them as :class:`Signals`).

Every signal of a group is also readable as an attribute of the result (``result.v_h`` is
``result.states["v_h"]``), and the ideal result keeps ``result.x``, the stacked 12-state: the
flat names of 0.1's ``SimResult`` / ``RealisticResult`` are read aliases kept for one release.

Examples
--------
>>> from aeroguide import Scenario
>>> from aeroguide.sim import simulate
>>> r = simulate(Scenario().with_updates({"sim.duration": 0.5}))
>>> r.states.labels
('p_h', 'v_h', 'p_r', 'v_r')
>>> r.states.units["v_h"], r.signal("tension").shape == r.t.shape
('m/s', True)
>>> bool(np.shares_memory(r.v_h, r.states["v_h"])), r.is_realistic
(True, False)
>>> sorted(r.columns())[:4]
['f_c_x', 'f_c_y', 'f_c_z', 'gamma_x']
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from aeroguide.params import Scenario
from aeroguide.sensor_table import SENSORS
from aeroguide.state import NX, P_H, P_R, V_H, V_R

if TYPE_CHECKING:
    from aeroguide.analysis.convergence import ConvergenceReport
    from aeroguide.realism import Realism, Subject
    from aeroguide.runtime.config import NodeConfig
    from aeroguide.sim.realistic_result import SensorSamples

__all__ = ["GROUPS", "SIGNALS", "Signals", "SimResult"]

SIGNALS: dict[str, tuple[str, str]] = {
    "p_h": ("m", "human handle position (true)"),
    "v_h": ("m/s", "human handle velocity (true)"),
    "p_r": ("m", "robot position"),
    "v_r": ("m/s", "robot velocity"),
    "p_v": ("m", "vehicle position"),
    "v_v": ("m/s", "vehicle velocity"),
    "p_ref": ("m", "the node's set-point (admittance reference) as the vehicle tracks it"),
    "v_ref": ("m/s", "velocity of the node's set-point"),
    "a_ref": ("m/s^2", "acceleration of the node's set-point"),
    "extra_damping": ("kg/s", "subject's extra damping"),
    "target_speed": ("m/s", "subject's target speed"),
    "cue_gate": ("1", "subject walking (1) or stopped (0)"),
    "force_rms": ("N", "perceived force oscillation (RMS)"),
    "u_a": ("N", "admittance input u_A (eqn:admittance)"),
    "gamma": ("N", "saturated guidance law γ, the desired guidance force"),
    "u_h": ("N", "subject (human intent) force u_H"),
    "f_c": ("N", "cable force on the human (true)"),
    "tension": ("N", "cable tension, zero when slack"),
    "goal_index": ("1", "index into scenario.reference.goals of the goal tracked"),
    "node_state": ("1", "aeroguide.runtime.NodeState code"),
    "f_meas": ("N", "force on the robot as available to the controller"),
    "p_h_meas": ("m", "handle position as available to the controller"),
    "p_r_meas": ("m", "robot position estimate as available"),
    "v_r_meas": ("m/s", "robot velocity estimate as available"),
    "force": ("N", "force on the robot as measured"),
    "handle": ("m", "handle position as measured"),
    "position": ("m", "robot position as measured"),
    "velocity": ("m/s", "robot velocity as measured"),
    "handle_velocity": ("m/s", "true handle velocity fed to the node (estimator 'measured')"),
    "v_h_est": ("m/s", "human velocity read by the law (NaN: no estimate yet)"),
    "est_status": ("1", "last estimator status code"),
    "b_h": ("kg/s", "true planar human damping b_H (human.b_h_steps)"),
    "b_h_est": ("kg/s", "the node's estimate b̂_H (controller.adaptation)"),
    "b_h_sd": ("kg/s", "standard deviation of b̂_H"),
    "b_a": ("kg/s", "planar b_A the node uses (adapted)"),
    "tank": ("J", "energy of the node's passivity tank"),
}
SIGNALS.update(  # a recorded sensor of the sensor list that is not named above
    {
        p.signal: (p.unit, f"{spec.name} ({p.truth}) as available to the controller")
        for spec in SENSORS
        for p in spec.parts
        if p.signal and p.signal not in SIGNALS
    }
)
"""Every signal name of every group: ``name → (unit, meaning)``."""

GROUPS = ("states", "inputs", "outputs", "measurements", "estimates")
"""The signal groups of :class:`SimResult` on its time vector ``t``, in lookup order."""

_AXES = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class Signals(Mapping[str, np.ndarray]):
    """Named signals sampled at the times ``t``: a read-only mapping name → array.

    Each array has shape (n,) or (n, k) with ``n = t.size``; units and meanings are in
    :data:`SIGNALS` (:attr:`units`).

    Raises
    ------
    ValueError
        If a name is not in :data:`SIGNALS` or an array's length is not ``t.size``.
    """

    t: np.ndarray
    data: Mapping[str, np.ndarray] = field(repr=False)

    def __post_init__(self) -> None:
        for name, a in self.data.items():
            if name not in SIGNALS:
                raise ValueError(f"signal {name!r} is not documented in SIGNALS")
            if a.shape[:1] != self.t.shape:
                raise ValueError(
                    f"signal {name!r} has {a.shape[0]} samples, its time vector {self.t.size}"
                )

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.data)

    def __len__(self) -> int:
        return len(self.data)

    def __repr__(self) -> str:
        return f"Signals({', '.join(self.data)}; n={self.t.size})"

    @property
    def labels(self) -> tuple[str, ...]:
        """The signal names, in order."""
        return tuple(self.data)

    @property
    def units(self) -> dict[str, str]:
        """``name → unit`` (SI; ``"1"`` for counts and codes)."""
        return {k: SIGNALS[k][0] for k in self.data}

    def columns(self) -> dict[str, np.ndarray]:
        """Flat 1-D columns: ``name`` for (n,) signals, ``name_x``/``_y``/``_z`` (or
        ``name_0``…) for the components of (n, k) ones."""
        out: dict[str, np.ndarray] = {}
        for name, a in self.data.items():
            if a.ndim == 1:
                out[name] = a
            else:
                tags = _AXES if a.shape[1] == 3 else tuple(map(str, range(a.shape[1])))
                out.update({f"{name}_{c}": a[:, i] for i, c in enumerate(tags)})
        return out


def signals(t: np.ndarray, **data: np.ndarray) -> Signals:
    """A :class:`Signals` on ``t`` (arrays made read-only)."""
    for a in (t, *data.values()):
        a.flags.writeable = False
    return Signals(t, data)


@dataclass(frozen=True, eq=False)
class SimResult:
    """One simulated trajectory, ideal (:func:`aeroguide.sim.simulate`, :func:`aeroguide.sim.
    reference.simulate_reference`) or realistic (:func:`aeroguide.sim.realistic.
    simulate_realistic`); see the module docstring for the groups.

    Attributes
    ----------
    scenario : Scenario
        The scenario passed in, unchanged.
    t : numpy.ndarray, shape (n,)
        Sample times [s] of the groups.
    states, inputs, outputs : Signals
    measurements, estimates : Signals or None
        Present for realistic runs only.
    final_state : numpy.ndarray
        The state at the end: ideal the 12-state (:mod:`aeroguide.state`), realistic the
        21-state (:mod:`aeroguide.sim.realistic_layout` ``S_*``).
    metrics : dict of str to float
        Over the final window ``scenario.sim.window``, from every physics step (independently
        of ``sim.record_dt``): :data:`aeroguide.sim.result.METRIC_NAMES` (ideal),
        :data:`aeroguide.sim.realistic_result.REALISTIC_METRIC_NAMES` (realistic).
    seed : int
    simulated_scenario : Scenario or None
        Realistic: the scenario the loop simulated (``scenario`` with the subject's effective
        ``human.m_h``, ``human.b_h``).
    subject, realism, node_config : the realistic run's subject, realism and guidance node
        settings (``GuidanceNode(scenario, node_config)`` is its controller); ``None`` ideal.
    effective : dict or None
        Realistic: the integer step counts and delays actually used.
    node : dict or None
        Realistic: the node's counters at the end (:data:`aeroguide.sim.realistic_node.
        NODE_COUNTERS`).
    samples : SensorSamples or None
        Realistic with ``keep_samples=True``: every sensor sample and control tick.
    """

    scenario: Scenario
    t: np.ndarray
    states: Signals
    inputs: Signals
    outputs: Signals
    final_state: np.ndarray
    metrics: dict[str, float] = field(repr=False)
    seed: int = 0
    measurements: Signals | None = field(default=None, repr=False)
    estimates: Signals | None = field(default=None, repr=False)
    simulated_scenario: Scenario | None = field(default=None, repr=False)
    subject: Subject | None = field(default=None, repr=False)
    realism: Realism | None = field(default=None, repr=False)
    node_config: NodeConfig | None = field(default=None, repr=False)
    effective: dict[str, float] | None = field(default=None, repr=False)
    node: dict[str, int] | None = field(default=None, repr=False)
    samples: SensorSamples | None = field(default=None, repr=False)

    @classmethod
    def ideal(
        cls,
        scenario: Scenario,
        t: np.ndarray,
        x: np.ndarray,
        u_a: np.ndarray,
        gamma: np.ndarray,
        f_c: np.ndarray,
        tension: np.ndarray,
        goal_index: np.ndarray,
        final_state: np.ndarray,
        metrics: dict[str, float],
        seed: int = 0,
    ) -> SimResult:
        """An ideal-loop result from the stacked 12-state ``x`` (n, 12) and the inputs and
        outputs at the times ``t`` (made read-only; the groups are views into ``x``)."""
        final_state.flags.writeable = False
        x.flags.writeable = False
        return cls(
            scenario=scenario,
            t=t,
            states=signals(t, p_h=x[:, P_H], v_h=x[:, V_H], p_r=x[:, P_R], v_r=x[:, V_R]),
            inputs=signals(t, u_a=u_a, gamma=gamma),
            outputs=signals(t, f_c=f_c, tension=tension, goal_index=goal_index),
            final_state=final_state,
            metrics=metrics,
            seed=seed,
        )

    @classmethod
    def from_record(
        cls, scenario: Scenario, rec: np.ndarray, goal_index: np.ndarray, x_final, acc
    ) -> SimResult:
        """Build a result from the kernel's sample rows (``kernel.REC`` columns), the goal
        index at each sample, the final state and the metric sums."""
        from aeroguide.sim import kernel as K
        from aeroguide.sim.result import metrics_from_sums

        rec.flags.writeable = False
        return cls.ideal(
            scenario,
            t=rec[:, K.REC_T],
            x=rec[:, K.REC_X],
            u_a=rec[:, K.REC_U_A],
            gamma=rec[:, K.REC_GAMMA],
            f_c=rec[:, K.REC_F_C],
            tension=rec[:, K.REC_TENSION],
            goal_index=goal_index,
            final_state=x_final,
            metrics=metrics_from_sums(acc),
            seed=scenario.sim.seed,
        )

    # -- named access ----------------------------------------------------------------------

    @property
    def is_realistic(self) -> bool:
        """Whether the run came from the realistic simulator (sensors, node, subject)."""
        return self.realism is not None

    @property
    def groups(self) -> dict[str, Signals]:
        """The groups present, by name (:data:`GROUPS` order)."""
        return {g: s for g in GROUPS if (s := getattr(self, g)) is not None}

    @property
    def labels(self) -> dict[str, tuple[str, ...]]:
        """The signal names of each group present."""
        return {g: s.labels for g, s in self.groups.items()}

    def signal(self, name: str) -> np.ndarray:
        """The signal ``name`` of whichever group holds it (shape (n,) or (n, k)).

        Raises
        ------
        KeyError
            If no group holds ``name``; the message lists the names there are.
        """
        for s in self.groups.values():
            if name in s:
                return s[name]
        have = [k for s in self.groups.values() for k in s]
        raise KeyError(f"no signal {name!r} in this result; it has {have}")

    def arrays(self) -> dict[str, np.ndarray]:
        """``t`` and every signal of every group, by name (what ``trajectory.npz`` stores)."""
        return {"t": self.t, **{k: v for s in self.groups.values() for k, v in s.items()}}

    def columns(self) -> dict[str, np.ndarray]:
        """Flat 1-D columns (``t``, then :meth:`Signals.columns` of each group), e.g. for a
        CSV file or ``pandas.DataFrame(result.columns())``."""
        out = {"t": self.t}
        for s in self.groups.values():
            out.update(s.columns())
        return out

    def __getattr__(self, name: str) -> Any:
        # Read aliases of 0.1's flat attributes (``result.v_h``): kept for one release.
        if not name.startswith("_"):
            for g in GROUPS:
                s = self.__dict__.get(g)
                if s is not None and name in s:
                    return s[name]
        if name == "x":  # the property below raised: a realistic run
            raise AttributeError("a realistic result has no 12-state x; see result.states")
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @cached_property
    def x(self) -> np.ndarray:
        """Ideal runs: the stacked state ``[p_H, v_H, p_R, v_R]``, shape (n, 12)
        (:mod:`aeroguide.state`)."""
        if self.is_realistic:
            raise AttributeError("x")
        x = np.empty((self.t.size, NX))
        for sl, name in ((P_H, "p_h"), (V_H, "v_h"), (P_R, "p_r"), (V_R, "v_r")):
            x[:, sl] = self.states[name]
        x.flags.writeable = False
        return x

    # -- derived ---------------------------------------------------------------------------

    @property
    def window(self) -> float:
        """Length of the final window of :attr:`metrics` [s]."""
        return self.scenario.sim.window

    @cached_property
    def slack(self) -> np.ndarray:
        """Whether the cable is slack (zero tension) at each sample, shape (n,)."""
        return self.outputs["tension"] <= 0.0

    @property
    def speed(self) -> np.ndarray:
        """Planar handle speed ‖v_H,xy‖ [m/s], shape (n,)."""
        v = self.states["v_h"]
        return np.hypot(v[:, 0], v[:, 1])

    @property
    def force_error(self) -> np.ndarray:
        """‖γ_xy − f_c,xy‖ [N], shape (n,)."""
        g, f = self.inputs["gamma"], self.outputs["f_c"]
        return np.hypot(g[:, 0] - f[:, 0], g[:, 1] - f[:, 1])

    @cached_property
    def convergence(self) -> ConvergenceReport:
        """Drift test of each of :attr:`metrics` over its window, on the recorded samples
        (:func:`aeroguide.analysis.convergence.check_convergence`): ``.converged``,
        ``.flags`` (``{metric: bool}``), ``.warnings()``.

        Raises
        ------
        ValueError
            If the window holds too few recorded samples (lower ``sim.record_dt``).
        """
        from aeroguide.analysis.convergence import check_convergence

        return check_convergence(
            self.t,
            self.states["v_h"],
            self.outputs["f_c"],
            self.inputs["gamma"],
            self.outputs["tension"],
            self.window,
        )

    @property
    def warnings(self) -> list[str]:
        """What the convergence check warns about (:attr:`convergence`), or why it could not
        run; empty when every metric settled."""
        try:
            return self.convergence.warnings()
        except ValueError as exc:
            return [f"unsettled: convergence not checked: {exc}"]
