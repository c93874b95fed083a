"""The one sensor list: every measurement stream of the guidance node, declared once.

Each entry of :data:`SENSORS` is a :class:`SensorSpec`; everything else is derived from the
list (``docs/conventions.md``, "How to extend: a sensor"):

- the node's stream table (:data:`aeroguide.runtime.layout.STREAMS`, rows in list order; the
  reason bits ``waiting:<name>`` / ``stale:<name>``), its range checks
  (:func:`aeroguide.runtime.streams.in_range` reads the tables of :func:`range_tables`,
  ``runtime.layout.RANGE_BOX_AXIS`` and ``RANGE_NORM_BOUND``), the timeouts
  (``NodeConfig.timeouts.<name>``, default :attr:`SensorSpec.timeout`), which streams gate
  guidance (:attr:`SensorSpec.required`) and the ingestion entry point
  (``GuidanceNode.on_measurement(name, t, *parts)`` and its named wrapper ``on_<name>``);
- the realism model (``Realism.sensing.<model>``: rate, noise, bias, latency, defaults here,
  :mod:`aeroguide.realism.sensing`) and the realistic loop's sample queue: periods and
  latencies per sensor, the noise of every sample, one sampling loop over the sensors
  (:mod:`aeroguide.sim.realistic_kernel`), the recorded measurement signals
  (``SimResult.measurements``, :attr:`Part.signal`).

A sensor value is one or two 3-vector :class:`Part`\\ s (at most :data:`MAX_VALUE` numbers, the
width of a stream row). Each part names the true quantity of the realistic loop it samples
(a field of :data:`TRUTH`, optionally one axis, ``"p_r.z"``) and its range rule
(:data:`RANGE_RULES`: ``"force"``, ``"speed"`` bound the norm by ``input_limits.max_force``
/ ``max_speed`` and need a whole 3-vector; ``"box"`` keeps each axis inside the workspace
box).

Examples
--------
>>> [s.name for s in SENSORS]
['wrench', 'handle_pose', 'odometry', 'handle_velocity']
>>> SENSORS[2].dim, [p.signal for p in SENSORS[2].parts], SENSORS[2].model
(6, ['p_r_meas', 'v_r_meas'], 'robot')
>>> truth_indices(SENSORS[2])
(9, 10, 11, 12, 13, 14)
>>> truth_indices(Part("z", "m", "p_r.z", "box", 0.1))
(11,)
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np

from aeroguide.layout import Layout

__all__ = [
    "MAX_VALUE",
    "RANGE_RULES",
    "SENSORS",
    "TRUTH",
    "Part",
    "SensorSpec",
    "range_tables",
    "truth_indices",
]

MAX_VALUE = 6
"""Numbers in one message value (a stream row's ``value``, ``ingest``'s ``a0..a5``)."""

TRUTH = Layout(
    "truth",
    [("f_robot", 3), ("p_h", 3), ("v_h", 3), ("p_r", 3), ("v_r", 3)],
)
"""The true quantities the realistic loop offers its sensors at every physics step (filled
by :mod:`aeroguide.sim.realistic_kernel`): the cable force on the robot ``−f_c`` [N], the
handle position and velocity, the robot position and velocity (``eqn:humanModel``,
``eqn:admittance``)."""

RANGE_RULES = ("force", "speed", "box")
"""Range rules of a part (``aeroguide.runtime.streams``, rule 5): ``‖part‖ ≤
input_limits.max_force``, ``‖part‖ ≤ input_limits.max_speed``, each axis inside
``input_limits.workspace_min .. workspace_max``."""

_AXES = "xyz"


class Part(NamedTuple):
    """One 3-vector (or one axis) of a sensor's value.

    ``signal``: name of the recorded "as available" signal of a realistic run
    (``SimResult.measurements``), ``None``: not recorded; ``unit``: its unit; ``truth``: the
    :data:`TRUTH` field sampled (``"p_r"``, or one axis ``"p_r.z"``); ``rule``: its range
    rule (:data:`RANGE_RULES`); ``noise_std``, ``bias``: default white-noise std per axis and
    constant bias of the realism model [unit]; ``key``: its name in a two-part sensor model's
    fields (``<key>_noise_std``, ``<key>_bias``); ``note``: where the defaults come from."""

    signal: str | None
    unit: str
    truth: str
    rule: str
    noise_std: float = 0.0
    bias: tuple[float, ...] = (0.0, 0.0, 0.0)
    key: str = ""
    note: str = ""


class SensorSpec(NamedTuple):
    """One measurement stream (module docstring).

    ``name``: stream name (``on_<name>``, ``timeouts.<name>``, ``stale:<name>``);
    ``description``; ``parts``; ``timeout``: default ``NodeConfig.timeouts.<name>`` [s];
    ``required``: when it gates guidance (``"always"``, ``"never"``, or ``"measured"``: with
    ``estimator.method == "measured"``); ``model``: its field of ``Realism.sensing``, or
    ``None`` for the exact truth fed at every control tick with no latency (and only when
    required); ``rate`` [Hz], ``latency`` [s]: the model's defaults; ``note``: their source.
    """

    name: str
    description: str
    parts: tuple[Part, ...]
    timeout: float
    required: Literal["always", "never", "measured"] = "always"
    model: str | None = None
    rate: float = 100.0
    latency: float = 0.0
    note: str = ""

    @property
    def dim(self) -> int:
        """Numbers in the value."""
        return sum(len(truth_indices(p)) for p in self.parts)


SENSORS: tuple[SensorSpec, ...] = (
    SensorSpec(
        name="wrench",
        description="force the cable applies to the robot, −f_c [N] (force-torque sensor)",
        parts=(
            Part(
                signal="f_meas",
                unit="N",
                truth="f_robot",
                rule="force",
                noise_std=0.05,
                bias=(0.03, -0.02, 0.05),
                note="assumption: a small 6-axis F/T sensor's resolution; residual offset "
                "after taring",
            ),
        ),
        timeout=0.05,
        model="force",
        rate=800.0,
        latency=0.0025,
        note="paper: Rokubi force-torque sensor at 800 Hz; latency: assumption, 2 samples of "
        "filtering and bus delay",
    ),
    SensorSpec(
        name="handle_pose",
        description="handle position p_H [m] (motion capture); feeds the velocity estimator",
        parts=(
            Part(
                signal="p_h_meas",
                unit="m",
                truth="p_h",
                rule="box",
                noise_std=0.0005,
                bias=(0.001, 0.0, 0.0),
                note="assumption: sub-millimetre marker noise; marker-to-attachment offset",
            ),
        ),
        timeout=0.1,
        model="handle",
        rate=100.0,
        latency=0.01,
        note="paper: motion capture of the handle at 100 Hz; latency: assumption, "
        "motion-capture pipeline delay",
    ),
    SensorSpec(
        name="odometry",
        description="robot position p_R [m] and velocity v_R [m/s] (EKF of mocap and IMU)",
        parts=(
            Part(
                signal="p_r_meas",
                unit="m",
                truth="p_r",
                rule="box",
                noise_std=0.002,
                bias=(0.002, -0.001, 0.0),
                key="position",
                note="assumption: mm-level mocap+IMU EKF; marker offset",
            ),
            Part(
                signal="v_r_meas",
                unit="m/s",
                truth="v_r",
                rule="speed",
                noise_std=0.01,
                key="velocity",
                note="velocity noise: assumption",
            ),
        ),
        timeout=0.1,
        model="robot",
        rate=100.0,
        latency=0.01,
        note="paper: EKF output at 100 Hz; latency: assumption, mocap pipeline + EKF ~10 ms",
    ),
    SensorSpec(
        name="handle_velocity",
        description="measured handle velocity v_H [m/s], the law's v_H with estimator.method = "
        '"measured"',
        parts=(Part(signal=None, unit="m/s", truth="v_h", rule="speed"),),
        timeout=0.1,
        required="measured",
    ),
)
"""The sensors, in stream-row order (which is also the order of messages of one instant in
the realistic loop and in ``aeroguide replay``)."""


def truth_indices(part_or_spec: Part | SensorSpec) -> tuple[int, ...]:
    """Offsets in :data:`TRUTH` that a part (or every part of a sensor, in order) samples."""
    if isinstance(part_or_spec, SensorSpec):
        return tuple(i for p in part_or_spec.parts for i in truth_indices(p))
    field, _, axis = part_or_spec.truth.partition(".")
    base = TRUTH.offset(field)
    if axis:
        return (base + _AXES.index(axis),)
    return tuple(range(base, base + 3))


def range_tables(sensors: tuple[SensorSpec, ...] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The range rules as data for the compiled check: ``box_axis`` (n, MAX_VALUE) int64, the
    workspace axis that value entry ``a`` must lie in (−1: none), and ``norm_bound`` (n, 2)
    int64, for the entries ``3g .. 3g+2``, the bound of their norm (−1 none, 0 max_force,
    1 max_speed); ``sensors``: default :data:`SENSORS`."""
    sensors = SENSORS if sensors is None else sensors
    n = len(sensors)
    box = np.full((n, MAX_VALUE), -1, dtype=np.int64)
    norm = np.full((n, 2), -1, dtype=np.int64)
    for s, spec in enumerate(sensors):
        if spec.dim > MAX_VALUE or len(spec.parts) > 2:
            raise ValueError(f"sensor {spec.name!r}: at most two parts and {MAX_VALUE} numbers")
        a = 0
        for part in spec.parts:
            if part.rule not in RANGE_RULES:
                raise ValueError(f"sensor {spec.name!r}: range rule {part.rule!r} not in "
                                 f"{RANGE_RULES}")  # fmt: skip
            idx = truth_indices(part)
            if part.rule == "box":
                axis = part.truth.partition(".")[2]
                for k in range(len(idx)):
                    box[s, a + k] = _AXES.index(axis) if axis else k
            elif len(idx) != 3 or a % 3:
                raise ValueError(f"sensor {spec.name!r}: a norm rule needs a whole 3-vector part")
            else:
                norm[s, a // 3] = RANGE_RULES.index(part.rule)
            a += len(idx)
    return box, norm
