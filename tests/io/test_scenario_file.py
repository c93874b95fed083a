"""Scenario files and --set overrides: the default file, round trips, and every bad input."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import aeroguide
from aeroguide.io.scenario_file import (
    ScenarioError,
    default_scenario_text,
    dump_scenario,
    load_scenario,
    parse_axis,
    parse_override,
)
from aeroguide.params import Scenario

DEFAULT_TOML = Path(aeroguide.__file__).parent / "scenarios" / "default.toml"


def errors_of(path=None, overrides=()) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides)
    return info.value.errors


# ------------------------------------------------------------------ the default file


def test_default_file_equals_default_scenario():
    assert load_scenario(DEFAULT_TOML) == Scenario()
    assert load_scenario(None) == Scenario()


def test_default_file_is_the_packaged_resource():
    assert default_scenario_text() == DEFAULT_TOML.read_text("utf-8")


def test_default_file_lists_every_parameter():
    """Every key is set explicitly, or (for the None defaults) shown as a commented line."""
    data = tomllib.loads(DEFAULT_TOML.read_text("utf-8"))
    dumped = Scenario().model_dump(mode="json")
    text = DEFAULT_TOML.read_text("utf-8")
    for section, fields in dumped.items():
        if not isinstance(fields, dict):
            assert data[section] == fields
            continue
        for key, value in fields.items():
            if value is None:
                assert re.search(rf"^# {key} = ", text, re.M), f"{section}.{key} undocumented"
            else:
                assert key in data[section], f"{section}.{key} missing from default.toml"


def _comment_block(text: str, section: str, key: str) -> str:
    """The line of ``key`` in ``[section]`` and the comment lines right above it."""
    lines = text.splitlines()
    start = lines.index(f"[{section}]")
    for i in range(start + 1, len(lines)):
        if re.match(rf"{key}\s*=", lines[i]):
            j = i
            while j > start + 1 and lines[j - 1].startswith("#"):
                j -= 1
            return "\n".join(lines[j : i + 1])
    raise AssertionError(f"{section}.{key} not found")


@pytest.mark.parametrize(
    ("section", "key", "tag"),
    [
        # the paper's experimental values (section EXPERIMENTAL VALIDATION)
        ("cable", "l_c", "paper: 1.5 m"),
        ("robot", "M_a", "paper: 5"),
        ("controller", "gamma_max", "paper: 3 N"),
        ("robot", "b_a", "paper: 13 kg/s"),
        # assumptions the paper does not fix
        ("human", "m_h", "assumption"),
        ("cable", "k_c", "assumption"),
        ("controller", "k_h", "assumption"),
        ("controller", "f_z", "assumption"),
        ("human", "b_h", "assumption"),
    ],
)
def test_default_file_says_where_values_come_from(section, key, tag):
    assert tag in _comment_block(DEFAULT_TOML.read_text("utf-8"), section, key)


def test_default_values_match_paper_and_assumptions():
    s = load_scenario(DEFAULT_TOML)
    assert (s.cable.l_c, s.robot.M_a, s.controller.gamma_max, s.robot.b_a) == (1.5, 5, 3, 13)
    assert (s.human.m_h, s.cable.k_c, s.controller.k_h, s.controller.f_z) == (70, 500, 1.5, 5)
    # b_H ≈ ‖γ_xy‖ / v̄_H = 3 N / 0.1 m/s (Table tab:damping_summary)
    assert s.human.b_h == pytest.approx(3.0 / 0.1)


# ------------------------------------------------------------------------- overrides


@pytest.mark.parametrize(
    ("text", "key", "value"),
    [
        ("reference.p_h=[10.0, 0.0, 0.0]", "reference.p_h", [10.0, 0.0, 0.0]),
        ("human.b_h=15", "human.b_h", 15),
        ("human.b_h = 15.5", "human.b_h", 15.5),
        ("controller.law=gamma_h", "controller.law", "gamma_h"),
        ('name="two words"', "name", "two words"),
        ("name=two words", "name", "two words"),
        ("sim.seed=7", "sim.seed", 7),
        ("x.flag=true", "x.flag", True),
        (
            "human.b_h=[[1, 0, 0], [0, 2, 0], [0, 0, 3]]",
            "human.b_h",
            [[1, 0, 0], [0, 2, 0], [0, 0, 3]],
        ),
        ("a.b={c = 1}", "a.b", {"c": 1}),
        ("sim.dt=1e-4", "sim.dt", 1e-4),
    ],
)
def test_parse_override_values(text, key, value):
    assert parse_override(text) == (key, value)


@pytest.mark.parametrize("word", ["nan", "inf", "-inf", "+nan"])
def test_parse_override_non_finite_are_floats(word):
    _, v = parse_override(f"human.m_h={word}")
    assert isinstance(v, float) and not math.isfinite(v)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("human.m_h", "expected KEY=VALUE"),
        ("=3", "must be a dotted path"),
        ("human..m_h=3", "must be a dotted path"),
        ("1abc=3", "must be a dotted path"),
        ("human.m_h=", "empty value"),
    ],
)
def test_parse_override_malformed(text, needle):
    with pytest.raises(ValueError, match=needle):
        parse_override(text)


@pytest.mark.parametrize(
    ("text", "key", "values"),
    [
        ("human.b_h=10:30:3", "human.b_h", [10.0, 20.0, 30.0]),  # numpy.linspace, ends included
        ("human.b_h = 1e1 : 2e1 : 1", "human.b_h", [10.0]),
        ("human.b_h=10:20:02", "human.b_h", [10.0, 20.0]),  # a range, not a TOML time of day
        ("robot.b_a=[13, 60.5]", "robot.b_a", [13, 60.5]),
        ("reference.p_h=[[5, 0, 0], [0, 5, 0]]", "reference.p_h", [[5, 0, 0], [0, 5, 0]]),
        ("controller.law=gamma,gamma_h", "controller.law", ["gamma", "gamma_h"]),
        ("human.m_h=60, 80,", "human.m_h", [60, 80]),
        ("human.m_h=70", "human.m_h", [70]),
    ],
)
def test_parse_axis_values(text, key, values):
    assert parse_axis(text) == (key, values)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("human.b_h", "--axis 'human.b_h': expected KEY=VALUE"),
        ("human.b_h=", "empty value"),
        ("human.b_h=[]", "no values"),
        ("human.b_h=10:30:0", r"COUNT must be in 1\.\.1000000"),
        ("human.b_h=0:1:1000000000000", r"COUNT must be in 1\.\.1000000"),
        ("reference.p_h=[1,0,0],[2,0,0]", "give lists or quoted strings as a TOML array"),
        ('name="a,b",c', "give lists or quoted strings as a TOML array"),
        ("human.b_h=a:30:2", "START and STOP of START:STOP:COUNT must be numbers"),
        ("human.b_h=inf:30:2", "must be finite"),
    ],
)
def test_parse_axis_malformed(text, needle):
    with pytest.raises(ValueError, match=needle):
        parse_axis(text)


def test_overrides_apply_in_order_over_a_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('name = "file"\n[human]\nb_h = 20.0\n[controller]\nlaw = "gamma_h"\n')
    s = load_scenario(f, ["human.b_h=15", "human.b_h=16", "robot.b_a=[10, 20, 30]"])
    assert s.name == "file" and s.controller.law == "gamma_h"
    assert s.human.b_h == 16.0 and s.robot.b_a == (10.0, 20.0, 30.0)


def test_empty_file_is_default(tmp_path):
    f = tmp_path / "empty.toml"
    f.write_text("")
    assert load_scenario(f) == Scenario()


# --------------------------------------------------------------------------- errors


def test_error_format_is_path_value_rule():
    assert errors_of(overrides=["human.m_h=-1"]) == ["human.m_h: value=-1: must be > 0"]


@pytest.mark.parametrize(
    ("override", "line"),
    [
        ("human.m_h=0", "human.m_h: value=0: must be > 0"),
        ("human.m_h=-70.5", "human.m_h: value=-70.5: must be > 0"),
        ("human.m_h=nan", "human.m_h: value=nan: must be a finite number (not NaN or inf)"),
        ("human.m_h=inf", "human.m_h: value=inf: must be a finite number (not NaN or inf)"),
        ("human.b_h=nan", "human.b_h: value=nan: must be a finite number (not NaN or inf)"),
        (
            "reference.p_h=[nan, 0, 0]",
            "reference.p_h[0]: value=nan: must be a finite number (not NaN or inf)",
        ),
        (
            "human.b_h=-3",
            "human.b_h: value=-3: must be positive definite, got eigenvalues [-3.0, -3.0, -3.0]",
        ),
        ("human.mass=70", "human.mass: value=70: unknown key"),
        ("humans.m_h=70", "humans.m_h: value=70: unknown key; did you mean human.m_h?"),
        ("human.b_hh=70", "human.b_hh: value=70: unknown key; did you mean human.b_h?"),
        ("duration=70", "duration: value=70: unknown key; did you mean sim.duration?"),
        ("controller.law=foo", "controller.law: value='foo': must be one of 'gamma' or 'gamma_h'"),
        (
            "sim.record_every=1.5",
            "sim.record_every: value=1.5: must be an integer ≥ 1 (physics steps per recorded "
            "sample; sim.record_dt sets the period in seconds)",
        ),
        ("initial.p_r=[1, 2]", "initial.p_r: value=[1, 2]: must have 3 entries"),
        (
            "adaptive.b_h_range=[50, 10]",
            "adaptive.b_h_range: value=(50.0, 10.0): must be (low, high) with low < high",
        ),
        ("sim.method=rk45", "sim.method: value='rk45': must be one of 'rk4', 'rk2' or 'euler'"),
        ("human=3", "human: value=3: must be a table (a section of keys)"),
        (
            "sim.control_dt=0.0015",
            "sim.control_dt: value=0.0015: must be an integer multiple "
            "(≥ 1) of dt = 0.001; the ratio is 1.5",
        ),
    ],
)
def test_single_fault_messages(override, line):
    assert errors_of(overrides=[override]) == [line]


@pytest.mark.parametrize("f_z", ["0", "-1", "686.7", "1000"])
def test_f_z_outside_theorem_range(f_z):
    """Theorem thm:stability needs 0 < f_z < m_H g = 686.7 N."""
    (line,) = errors_of(overrides=[f"controller.f_z={f_z}"])
    assert line.startswith(f"controller.f_z: value={float(f_z)}: must satisfy 0 < f_z <")
    assert "686.7 N" in line and "thm:stability" in line


def test_f_z_bound_follows_the_human_mass():
    (line,) = errors_of(overrides=["human.m_h=0.5"])  # m_H g = 4.905 N < f_z = 5 N
    assert line.startswith("controller.f_z: value=5.0:") and "4.905 N" in line
    assert load_scenario(None, ["human.m_h=0.5", "controller.f_z=4.9"]).controller.f_z == 4.9


def test_all_faults_reported_at_once():
    errs = errors_of(
        overrides=[
            "human.m_h=-1",
            "human.b_h=nan",
            "human.mass=70",
            "sim.control_dt=0.0015",
            "controller.law=gamma_x",
            "oops",
            "human.m_h.y=2",
            "robot.b_a.x=1",
        ]
    )
    assert errs == [
        "--set 'oops': expected KEY=VALUE (e.g. --set human.b_h=15)",
        "--set human.m_h.y: human.m_h is a value (-1), not a section",
        "human.m_h: value=-1: must be > 0",
        "human.b_h: value=nan: must be a finite number (not NaN or inf)",
        "human.mass: value=70: unknown key",
        "robot.b_a: value={x = 1}: must be a number, a list of 3 numbers or a 3×3 matrix "
        "(3 lists of 3 numbers)",
        "controller.law: value='gamma_x': must be one of 'gamma' or 'gamma_h'",
        "sim.control_dt: value=0.0015: must be an integer multiple (≥ 1) of dt = 0.001; "
        "the ratio is 1.5",
    ]


def test_union_gain_errors_merge_into_one_line():
    (line,) = errors_of(overrides=["human.b_h=[1, 2]"])
    assert line == (
        "human.b_h: value=[1, 2]: must be a number, a list of 3 numbers or a 3×3 matrix "
        "(3 lists of 3 numbers)"
    )


def test_errors_from_file_carry_paths(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[human]\nm_h = -1\nheight = 1.8\n[cable]\nk_c = 0\n")
    assert errors_of(f) == [
        "human.m_h: value=-1: must be > 0",
        "human.height: value=1.8: unknown key",
        "cable.k_c: value=0: must be > 0",
    ]


def test_missing_file_is_named_with_set_errors(tmp_path):
    f = tmp_path / "nope.toml"
    errs = errors_of(f, ["oops"])
    assert errs[0] == f"{f}: no such file"
    assert "--set 'oops'" in errs[1]


def test_directory_and_binary_files(tmp_path):
    assert errors_of(tmp_path) == [f"{tmp_path}: is a directory, not a scenario file"]
    b = tmp_path / "bin.toml"
    b.write_bytes(b"\xff\xfe\x00")
    (line,) = errors_of(b)
    assert line.startswith(f"{b}: not UTF-8 text")


def test_toml_syntax_error_names_file_and_line(tmp_path):
    f = tmp_path / "syntax.toml"
    f.write_text('name = "x"\n[human]\nm_h = = 3\n')
    (line,) = errors_of(f)
    assert line.startswith(f"{f}:3:") and "invalid TOML" in line


def test_toml_error_at_end_of_document_names_last_line(tmp_path):
    f = tmp_path / "unclosed.toml"
    f.write_text("[human]\nm_h = 70\nb_h = [1, 2\n")
    (line,) = errors_of(f)
    assert line.startswith(f"{f}:3: invalid TOML: Unclosed array")


def test_scenario_error_is_value_error_with_all_lines():
    with pytest.raises(ValueError) as info:
        load_scenario(None, ["human.m_h=-1", "cable.l_c=0"])
    err = info.value
    assert isinstance(err, ScenarioError)
    text = str(err)
    assert text.startswith("invalid scenario (built-in default scenario with --set overrides)")
    assert "2 errors" in text
    assert all(line in text for line in err.errors)


# ---------------------------------------------------------------------------- dump


ROUND_TRIP = [
    {},
    {"human.b_h": [10.0, 20.0, 30.0], "robot.M_a": [[5, 1, 0], [1, 5, 0], [0, 0, 5]]},
    {"reference.waypoints": [[1.0, 2.0, 0.0], [3.0, -1.0, 0.0]], "initial.p_r": [0, 0, 2]},
    {"sim.control_dt": 0.01, "sim.metrics_window": 7.5, "controller.law": "gamma_h"},
    {"name": 'quote " backslash \\ ünïcode', "sim.dt": 1.25e-05, "sim.duration": 0.5},
]


@pytest.mark.parametrize("updates", ROUND_TRIP)
def test_dump_round_trips(tmp_path, updates):
    s = Scenario().with_updates(updates)
    f = tmp_path / "s.toml"
    f.write_text(dump_scenario(s), encoding="utf-8")
    assert load_scenario(f) == s


def test_dump_omits_none_and_is_complete():
    text = dump_scenario(Scenario())
    data = tomllib.loads(text)
    assert "p_r" not in data["initial"] and "control_dt" not in data["sim"]
    assert data == Scenario().model_dump(mode="json", exclude_none=True)


@settings(max_examples=40, deadline=None)
@given(
    m_h=st.floats(1.0, 500.0),
    b_h=st.tuples(*[st.floats(1e-3, 1e4)] * 3),
    k_c=st.floats(1e-3, 1e6),
    goal=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
)
def test_dump_round_trips_floats_exactly(m_h, b_h, k_c, goal):
    s = Scenario().with_updates(
        {
            "human.m_h": m_h,
            "human.b_h": b_h,
            "cable.k_c": k_c,
            "reference.p_h": [goal[0], goal[1], 0.0],
        }
    )
    back = Scenario.model_validate(tomllib.loads(dump_scenario(s)))
    assert back == s
