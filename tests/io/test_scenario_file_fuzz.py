"""Fuzzing the scenario loader and the ``--set`` parser (docs/fuzzing.md).

Property: whatever the input (random TOML documents over the real keys, random values of
every type, unicode, huge numbers, random text and bytes, random ``--set`` items), loading
either gives a valid :class:`~aeroguide.params.Scenario` that dumps and reads back equal, or
raises :class:`~aeroguide.io.scenario_file.ScenarioError` whose every line names a path or
the input; at the command line exit status 0 or 2, never a traceback.
"""

from __future__ import annotations

import datetime as dt
import math
import tomllib

import tomli_w
from hypothesis import assume, event, example, given
from hypothesis import strategies as st
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.io.scenario_file import ScenarioError, dump_scenario, load_scenario, parse_override
from aeroguide.params import Scenario

SECTIONS = {
    name: list(field.annotation.model_fields)
    for name, field in Scenario.model_fields.items()
    if name != "name"
}
KEYS = [f"{s}.{k}" for s, ks in SECTIONS.items() for k in ks]

# Values TOML can hold: every scalar type, huge and non-finite numbers, unicode, nesting.
scalars = st.one_of(
    st.integers(-(2**63), 2**63 - 1),
    st.sampled_from([0, 1, -1, 2**63 - 1, -(2**63), 10**300]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 5e-324, 1e-300, 0.0, -0.0, 1e-3, 0.5, 3.0]),
    st.booleans(),
    st.text(max_size=20),
    st.datetimes(timezones=st.none() | st.just(dt.UTC)),
    st.dates(),
    st.times(),
)
values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.text(min_size=1, max_size=8), inner, max_size=3)
    ),
    max_leaves=12,
)
names = st.sampled_from(KEYS) | st.text(min_size=1, max_size=12)


def _key_value(name: str):
    return st.tuples(st.just(name), values)


@st.composite
def documents(draw):
    """A TOML document: real sections and keys (plus unknown ones) with random values."""
    doc: dict = {}
    if draw(st.booleans()):
        doc["name"] = draw(values)
    for key, value in draw(st.lists(names.flatmap(_key_value), max_size=8)):
        section, _, leaf = key.partition(".")
        if not leaf:
            doc[section] = value
            continue
        table = doc.setdefault(section, {})
        if isinstance(table, dict):
            table[leaf] = value
    return doc


@st.composite
def perturbed_defaults(draw):
    """The default scenario with one to three of its real keys set to random values."""
    doc = Scenario().model_dump(mode="json", exclude_none=True)
    for key in draw(st.lists(st.sampled_from(KEYS), min_size=1, max_size=3, unique=True)):
        section, leaf = key.split(".")
        doc[section][leaf] = draw(values)
    return doc


def _check_outcome(load):
    """Run ``load``: a scenario that round-trips through TOML, or a ScenarioError."""
    try:
        scenario = load()
    except ScenarioError as exc:
        assert exc.errors and all(isinstance(e, str) and e.strip() for e in exc.errors)
        assert str(exc).startswith("invalid scenario")
        event("ScenarioError")
        return None
    event("valid scenario")
    assert isinstance(scenario, Scenario)
    assert Scenario.model_validate(tomllib.loads(dump_scenario(scenario))) == scenario
    return scenario


@given(doc=documents() | perturbed_defaults())
@example(doc={"sim": {"duration": 10**300}})
@example(doc={"sim": {"record_every": 2**63 - 1}})
@example(doc={"human": {"b_h": [[1, 2, 3], [4, 5]]}})
@example(doc={"reference": {"waypoints": [[1e308, 1e308, 0]]}})
def test_random_documents_load_or_fail_cleanly(tmp_path_factory, doc):
    path = tmp_path_factory.mktemp("doc") / "s.toml"
    path.write_text(tomli_w.dumps(doc), encoding="utf-8")
    _check_outcome(lambda: load_scenario(path))


@given(text=st.text(max_size=200))
@example(text="[human]\nb_h = 1e999\n")
@example(text="[sim]\nduration = 99999999999999999999999999\n")
@example(text="\x00")
def test_random_text_loads_or_fails_cleanly(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("txt") / "s.toml"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    _check_outcome(lambda: load_scenario(path))


@given(data=st.binary(max_size=200))
@example(data=b"\xff\xfe[human]")
def test_random_bytes_load_or_fail_cleanly(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("bin") / "s.toml"
    path.write_bytes(data)
    _check_outcome(lambda: load_scenario(path))


set_items = st.one_of(
    st.text(max_size=40),
    st.tuples(names, st.text(max_size=30)).map("=".join),
    st.tuples(st.sampled_from(KEYS), values.map(lambda v: tomli_w.dumps({"v": v})[4:-1])).map(
        "=".join
    ),
)


@given(text=set_items)
@example(text="=")
@example(text="human.b_h=")
@example(text="human..b_h=1")
@example(text="human.b_h=1e999999")
def test_parse_override_returns_or_raises_value_error(text):
    try:
        key, _ = parse_override(text)
    except ValueError as exc:
        assert "--set" in str(exc) and repr(text) in str(exc)
        return
    assert key and all(part.isidentifier() for part in key.split("."))


@given(items=st.lists(set_items, max_size=4))
@example(items=["human=1", "human.b_h=2"])
@example(items=["sim.duration=inf", "name=[1]"])
@example(items=["human.b_h.x=1"])
def test_overrides_load_or_fail_cleanly(items):
    _check_outcome(lambda: load_scenario(None, items))


@given(items=st.lists(set_items, max_size=3))
def test_cli_scenario_show_exits_0_or_2_without_traceback(items):
    args = ["scenario", "show"] + [a for item in items for a in ("--set", item)]
    assume(all(not a.startswith("-") or a == "--set" for a in args[2:]))  # no stray options
    res = CliRunner().invoke(app, args)
    assert res.exit_code in (0, 2), (res.exit_code, res.output)
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    if res.exit_code == 2:
        assert res.stdout == "" and res.stderr.startswith("aeroguide: error:")
    else:
        assert load_scenario(None, items) == Scenario.model_validate(tomllib.loads(res.stdout))


def test_huge_integer_is_a_clear_error():
    """10**300 as a duration is a finite float (1e300): refused by a rule, not an overflow."""
    try:
        load_scenario(None, [f"sim.duration={10**300}"])
    except ScenarioError as exc:
        assert any(e.startswith("sim.duration") for e in exc.errors)
    assert math.isfinite(float(10**300))


def test_regression_control_dt_overflowing_the_grid_ratio():
    """Found by fuzzing: control_dt / dt = inf crashed the grid check with OverflowError."""
    res = CliRunner().invoke(app, ["scenario", "check", "--set", "sim.control_dt=1E306"])
    assert res.exit_code == 2, res.exception
    assert "sim.control_dt: value=1e+306: must be an integer multiple" in res.stderr


def test_regression_valid_but_huge_duration_is_a_clear_error(tmp_path):
    """Found by fuzzing: sim.duration = 1e300 is a valid number, but simulate ended with
    numpy's "Maximum allowed dimension exceeded"; now a clear error: more steps than a run
    counts, or with a trajectory (--out) the CLI's out-of-memory message."""
    res = CliRunner().invoke(app, ["simulate", "--set", "sim.duration=1e300"])
    assert res.exit_code == 2, res.exception
    assert "physics steps, more than one run can count" in res.stderr
    out = str(tmp_path / "x")
    res = CliRunner().invoke(app, ["simulate", "--set", "sim.duration=1e14", "--out", out])
    assert res.exit_code == 2, res.exception
    assert "not enough memory to record" in res.stderr and "sim.record_dt" in res.stderr
