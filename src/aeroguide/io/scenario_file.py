"""Scenario files (TOML) and ``--set KEY=VALUE`` overrides, with every fault reported at once.

A scenario file is the TOML form of :class:`aeroguide.params.Scenario`: top-level ``name`` and
one table per section (``[human]``, ``[cable]``, ``[robot]``, ``[controller]``, ``[reference]``,
``[initial]``, ``[sim]``), and optionally ``[realism]``
(:class:`~aeroguide.realism.settings.RealismSettings`, read by ``aeroguide simulate
--realistic`` through :func:`load_scenario_file`; every command validates it, the others
ignore it). Missing keys take their defaults, so an empty file is the default scenario. The
packaged ``scenarios/default.toml`` lists every parameter with a comment saying where its
value comes from (the paper or an assumption).

An override ``KEY=VALUE`` sets the dotted path ``KEY`` to ``VALUE`` parsed as a TOML value
(``reference.p_h=[10.0, 0.0, 0.0]``, ``human.b_h=15``, ``human.m_h=nan``); a ``VALUE`` that is
not valid TOML is taken as a string (``controller.law=gamma_h``).

Every fault (malformed overrides, unknown keys, out-of-range values, NaN, the paper's
conditions checked by :mod:`aeroguide.params`) is collected into one :class:`ScenarioError`
whose lines read ``dotted.path: value=<v>: <rule>``.

Examples
--------
>>> s = load_scenario(None, ["human.b_h=15", "controller.law=gamma_h"])
>>> s.human.b_h, s.controller.law
(15.0, 'gamma_h')
>>> try:
...     load_scenario(None, ["human.m_h=-1", "human.mass=70", "sim.dt=nan"])
... except ScenarioError as e:
...     print("\\n".join(e.errors))
human.m_h: value=-1: must be > 0
human.mass: value=70: unknown key
sim.dt: value=nan: must be a finite number (not NaN or inf)
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
from pydantic import ValidationError

from aeroguide import __version__
from aeroguide.io.validation_errors import fmt_value as _fmt
from aeroguide.io.validation_errors import format_validation_error
from aeroguide.params import Scenario
from aeroguide.realism.settings import RealismSettings

__all__ = [
    "DEFAULT_SCENARIO_RESOURCE",
    "REALISTIC_CONTROL_DT",
    "REALISTIC_DT",
    "LoadedScenario",
    "ScenarioError",
    "default_scenario_text",
    "dump_scenario",
    "format_validation_error",
    "load_scenario",
    "load_scenario_file",
    "parse_override",
]

DEFAULT_SCENARIO_RESOURCE = "scenarios/default.toml"
"""Location of the commented default scenario inside the ``aeroguide`` package."""

_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")
_TOML_POS = re.compile(r"^(?P<msg>.*?)\s*\(at line (?P<line>\d+), column (?P<col>\d+)\)$")


class ScenarioError(ValueError):
    """Invalid scenario input: a list of messages, one per fault, all found in one pass.

    Parameters
    ----------
    errors : sequence of str
        One line per fault, ``dotted.path: value=<v>: <rule>`` for parameter faults, or a
        message naming the file (and line) or the malformed ``--set`` argument.
    source : str
        What was being read, for the first line of ``str(err)``.

    Examples
    --------
    >>> err = ScenarioError(["human.m_h: value=-1: must be > 0"], "my.toml")
    >>> print(err)
    invalid scenario (my.toml), 1 error:
      human.m_h: value=-1: must be > 0
    >>> isinstance(err, ValueError), err.errors
    (True, ['human.m_h: value=-1: must be > 0'])
    """

    def __init__(self, errors: Sequence[str], source: str = "scenario") -> None:
        self.errors: list[str] = list(errors)
        self.source = source
        super().__init__(self.errors)

    def __str__(self) -> str:
        n = len(self.errors)
        head = f"invalid scenario ({self.source}), {n} error{'s' if n != 1 else ''}:"
        return "\n  ".join([head, *self.errors])


# --------------------------------------------------------------------------- overrides


def parse_override(
    text: str, option: str = "--set", example: str = "human.b_h=15"
) -> tuple[str, Any]:
    """Split ``KEY=VALUE`` into a dotted key and a TOML-parsed value.

    Parameters
    ----------
    text : str
        ``KEY=VALUE``; ``KEY`` is a dotted path of identifiers, ``VALUE`` a TOML value
        (number, ``nan``, ``inf``, boolean, ``"string"``, ``[array]``, ``{inline = table}``)
        or, when it is not valid TOML, a bare string.
    option, example : str
        The command-line option and an example ``KEY=VALUE`` of it, for the messages.

    Returns
    -------
    key : str
    value : object

    Raises
    ------
    ValueError
        Without ``=``, with an empty or malformed key, or an empty value.

    Examples
    --------
    >>> parse_override("reference.p_h=[10.0, 0.0, 0.0]")
    ('reference.p_h', [10.0, 0.0, 0.0])
    >>> parse_override("human.b_h = 15"), parse_override("controller.law=gamma_h")
    (('human.b_h', 15), ('controller.law', 'gamma_h'))
    >>> parse_override("human.m_h")
    Traceback (most recent call last):
    ...
    ValueError: --set 'human.m_h': expected KEY=VALUE (e.g. --set human.b_h=15)
    """
    if "=" not in text:
        raise ValueError(f"{option} {text!r}: expected KEY=VALUE (e.g. {option} {example})")
    key, raw = (part.strip() for part in text.split("=", 1))
    if not _KEY.fullmatch(key):
        raise ValueError(
            f"{option} {text!r}: key {key!r} must be a dotted path of names "
            f"(e.g. {example.partition('=')[0]})"
        )
    if not raw:
        raise ValueError(f"{option} {text!r}: empty value")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare word such as gamma_h
    return key, value


MAX_AXIS_COUNT = 1_000_000
"""Largest COUNT of an ``--axis KEY=START:STOP:COUNT``."""

_RANGE = re.compile(r"\s*([^:]+):([^:]+):\s*(\d+)\s*")


def parse_axis(text: str) -> tuple[str, list[Any]]:
    """Split a sweep axis ``KEY=VALUES`` into a dotted key and its list of values.

    ``VALUES`` is ``START:STOP:COUNT`` (COUNT evenly spaced numbers from START to STOP, both
    included, as :func:`numpy.linspace`), a TOML array (``[15, 30]``, ``[[5, 0, 0], [0, 5,
    0]]``), or comma-separated items each read as by :func:`parse_override` (``gamma,gamma_h``).

    Raises
    ------
    ValueError
        Naming the option, the text and the rule it breaks.

    Examples
    --------
    >>> parse_axis("human.b_h=10:30:3")
    ('human.b_h', [10.0, 20.0, 30.0])
    >>> parse_axis("controller.law=gamma,gamma_h"), parse_axis("reference.p_h=[[5, 0, 0]]")
    (('controller.law', ['gamma', 'gamma_h']), ('reference.p_h', [[5, 0, 0]]))
    >>> parse_axis("human.b_h=10:30:0")
    Traceback (most recent call last):
    ...
    ValueError: --axis 'human.b_h=10:30:0': COUNT must be in 1..1000000
    >>> parse_axis("human.b_h=10:60")
    Traceback (most recent call last):
    ...
    ValueError: --axis 'human.b_h=10:60': a range is KEY=START:STOP:COUNT with a whole COUNT ...
    """
    key, value = parse_override(text, "--axis", "human.b_h=10:60:6")
    raw = text.split("=", 1)[1].strip()
    if m := _RANGE.fullmatch(raw):  # before TOML: "10:20:30" would be a time of day
        try:
            start, stop = float(m[1]), float(m[2])
        except ValueError:
            raise ValueError(
                f"--axis {text!r}: START and STOP of START:STOP:COUNT must be numbers"
            ) from None
        count = int(m[3])
        if not 1 <= count <= MAX_AXIS_COUNT:
            raise ValueError(f"--axis {text!r}: COUNT must be in 1..{MAX_AXIS_COUNT}")
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise ValueError(f"--axis {text!r}: START and STOP must be finite")
        values = np.linspace(start, stop, count).tolist()
    elif isinstance(value, list):
        values = value
    elif isinstance(value, str) and ":" in raw and raw[0] not in "\"'":  # a broken range
        raise ValueError(
            f"--axis {text!r}: a range is KEY=START:STOP:COUNT with a whole COUNT (e.g. "
            "human.b_h=10:60:6); the other forms are a TOML array KEY=[v1, v2] and a comma "
            "list KEY=v1,v2"
        )
    elif isinstance(value, str) and "," in raw:
        if any(c in raw for c in "[]{}\"'"):
            raise ValueError(
                f"--axis {text!r}: a comma list holds plain numbers or words; give lists or "
                "quoted strings as a TOML array, e.g. reference.p_h=[[5, 0, 0], [0, 5, 0]]"
            )
        values = [parse_override(f"{key}={item}")[1] for item in raw.split(",") if item.strip()]
    else:
        values = [value]
    if not values:
        raise ValueError(f"--axis {text!r}: no values")
    return key, values


def _apply(data: dict[str, Any], key: str, value: Any) -> None:
    node = data
    *parents, leaf = key.split(".")
    for i, name in enumerate(parents):
        child = node.setdefault(name, {})
        if not isinstance(child, dict):
            where = ".".join(parents[: i + 1])
            raise ValueError(f"--set {key}: {where} is a value ({_fmt(child)}), not a section")
        node = child
    node[leaf] = value


# ------------------------------------------------------------------------- formatting


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ScenarioError([f"{path}: no such file"], str(path)) from None
    except IsADirectoryError:
        raise ScenarioError([f"{path}: is a directory, not a scenario file"], str(path)) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError([f"{path}: not UTF-8 text ({exc.reason})"], str(path)) from None
    except OSError as exc:
        raise ScenarioError([f"{path}: cannot read: {exc.strerror or exc}"], str(path)) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = _TOML_POS.match(str(exc))
        if m:
            where, msg = f"{path}:{m['line']}:{m['col']}", m["msg"]
        elif str(exc).endswith("(at end of document)"):
            where, msg = f"{path}:{len(text.splitlines()) or 1}", str(exc)
        else:
            where, msg = str(path), str(exc)
        raise ScenarioError([f"{where}: invalid TOML: {msg}"], str(path)) from None


class _FileModel(Scenario):
    """What a scenario file may hold: the scenario and an optional ``[realism]`` section
    (validated together, so that an error or a closest-key hint may point into either)."""

    realism: RealismSettings | None = None


REALISTIC_DT, REALISTIC_CONTROL_DT = 0.00125, 0.01
"""Time grid of a realistic run when the scenario sets neither ``sim.dt`` nor
``sim.control_dt`` (:func:`load_scenario_file` with ``realistic=True``): the reproduction's,
1/800 s (the force sensor's period) and 100 Hz control (``aeroguide reproduce``)."""


@dataclass(frozen=True)
class LoadedScenario:
    """A scenario file's content: the scenario and its ``[realism]`` section (``None`` if
    it has none, unless loaded with ``realistic=True``: then the defaults)."""

    scenario: Scenario
    realism: RealismSettings | None


def load_scenario(path: str | Path | None = None, overrides: Iterable[str] = ()) -> Scenario:
    """Read and validate a scenario from a TOML file and ``KEY=VALUE`` overrides.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        TOML scenario file; ``None`` starts from the defaults of
        :class:`~aeroguide.params.Scenario` (equal to the packaged ``default.toml``).
    overrides : iterable of str
        ``KEY=VALUE`` items applied in order over the file (see :func:`parse_override`).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        With every fault found: malformed overrides, a missing or unreadable file, a TOML
        syntax error (file and line), unknown keys and invalid values (path, value, rule).

    Examples
    --------
    >>> load_scenario(None, ["sim.duration=2", "reference.p_h=[3.0, 4.0, 0.0]"]).reference.p_h
    (3.0, 4.0, 0.0)
    """
    return load_scenario_file(path, overrides).scenario


def load_scenario_file(
    path: str | Path | None = None, overrides: Iterable[str] = (), *, realistic: bool = False
) -> LoadedScenario:
    """:func:`load_scenario`, with the file's ``[realism]`` section
    (:class:`~aeroguide.realism.settings.RealismSettings`, ``realism.*`` overrides).

    A ``[realism]`` section is always validated (its faults are reported as the scenario's,
    ``realism.sensing.force.rate: value=-1: must be > 0``); only ``simulate --realistic``
    uses it. With ``realistic=True`` a missing section is the defaults, and a scenario that
    sets neither ``sim.dt`` nor ``sim.control_dt`` gets :data:`REALISTIC_DT` and
    :data:`REALISTIC_CONTROL_DT` (the default 1 ms step is no whole fraction of the 800 Hz
    force sensor's period).

    Examples
    --------
    >>> f = load_scenario_file(None, ["realism.subject.kind=reactive"], realistic=True)
    >>> f.realism.subject.kind, f.scenario.sim.dt, f.scenario.sim.control_dt
    ('reactive', 0.00125, 0.01)
    >>> load_scenario_file(None).realism is None
    True
    """
    overrides = list(overrides)
    source = "built-in default scenario" if path is None else str(path)
    if overrides:
        source += " with --set overrides"
    errors: list[str] = []
    parsed: list[tuple[str, Any]] = []
    for text in overrides:
        try:
            parsed.append(parse_override(text))
        except ValueError as exc:
            errors.append(str(exc))
    data: dict[str, Any] = {}
    if path is not None:
        try:
            data = _read_toml(Path(path))
        except ScenarioError as exc:
            raise ScenarioError([*exc.errors, *errors], source) from None
    for key, value in parsed:
        try:
            _apply(data, key, value)
        except ValueError as exc:
            errors.append(str(exc))
    rz = data.get("realism")
    if isinstance(rz, dict) and isinstance(rz.get("sensing"), dict):
        # a sensor given in part keeps its other defaults (they are not field defaults)
        rz["sensing"] = _merged(RealismSettings().sensing.model_dump(mode="json"), rz["sensing"])
    sim = data.get("sim")
    if realistic and (sim is None or isinstance(sim, dict)):
        sim = data.setdefault("sim", {})
        if "dt" not in sim and "control_dt" not in sim:
            sim.update(dt=REALISTIC_DT, control_dt=REALISTIC_CONTROL_DT)
    try:
        model = _FileModel.model_validate(data)
    except ValidationError as exc:
        errors.extend(format_validation_error(exc, _FileModel))
    if errors:
        raise ScenarioError(errors, source)
    realism = model.realism
    if realistic and realism is None:
        realism = RealismSettings()
    scenario = Scenario.model_validate({k: v for k, v in data.items() if k != "realism"})
    return LoadedScenario(scenario, realism)


def _merged(base: dict[str, Any], given: dict[str, Any]) -> dict[str, Any]:
    """``given`` over ``base``, table by table."""
    out = dict(base)
    for k, v in given.items():
        b = out.get(k)
        out[k] = _merged(b, v) if isinstance(b, dict) and isinstance(v, dict) else v
    return out


def _toml_literal(value: Any) -> str:
    """One TOML value; arrays inline on one line, scalars formatted by tomli-w."""
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_literal(v) for v in value) + "]"
    return tomli_w.dumps({"v": value})[len("v = ") : -1]


def _toml_table(data: dict[str, Any], name: str = "") -> list[str]:
    lines = [f"[{name}]"] if name else []
    tables = []
    for key, value in data.items():
        if isinstance(value, dict):
            tables.append((key, value))
        else:
            lines.append(f"{key} = {_toml_literal(value)}")
    for key, value in tables:
        lines += ["", *_toml_table(value, f"{name}.{key}" if name else key)]
    return lines


def dump_scenario(scenario: Scenario, realism: RealismSettings | None = None) -> str:
    """The full scenario as TOML text (``None`` values omitted) that :func:`load_scenario` reads
    back to an equal scenario; with ``realism``, its ``[realism]`` section too (read back by
    :func:`load_scenario_file`).

    Examples
    --------
    >>> text = dump_scenario(Scenario().with_updates({"human.b_h": [10.0, 20.0, 30.0]}))
    >>> print(text[text.index("[human]"):text.index("[cable]")])
    [human]
    m_h = 70.0
    b_h = [10.0, 20.0, 30.0]
    u_h = [0.0, 0.0, 0.0]
    b_h_steps = []
    <BLANKLINE>
    >>> tomllib.loads(text)["cable"]
    {'k_c': 500.0, 'l_c': 1.5}
    """
    data = scenario.model_dump(mode="json", exclude_none=True)
    if realism is not None:
        data["realism"] = realism.model_dump(mode="json", exclude_none=True)
    head = [
        f"# aeroguide {__version__} scenario; run it with `aeroguide simulate FILE`.",
        "# SI units; the packaged scenarios/default.toml explains every key.",
        "",
    ]
    return "\n".join([*head, *_toml_table(data)]) + "\n"


def default_scenario_text() -> str:
    """Text of the packaged, commented ``scenarios/default.toml`` (equal to ``Scenario()``).

    Examples
    --------
    >>> "[controller]" in default_scenario_text()
    True
    """
    return resources.files("aeroguide").joinpath(DEFAULT_SCENARIO_RESOURCE).read_text("utf-8")
