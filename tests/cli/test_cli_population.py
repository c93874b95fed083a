"""``aeroguide reproduce --subjects N`` end to end: the files, the shares consistent with
``subjects.csv`` and ``results.csv``, bad N refused with the option, value and rule."""

import csv
import json

import pytest
from cli_checks import assert_bad_input
from typer.testing import CliRunner

from aeroguide.cli import app
from aeroguide.experiments.report_files import POPULATION_FILES

SHORT = ["--set", "duration=3", "--set", "window=1.5"]


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("pop") / "out"
    res = run("reproduce", "--subjects", "4", "--out", out, "--json", *SHORT)
    assert res.exit_code == 0, res.output
    return out, json.loads(res.stdout)


def test_writes_every_file_and_nothing_else(study):
    out, summary = study
    written = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}
    assert written == set(POPULATION_FILES.values())
    assert (summary["n_subjects"], summary["n_runs"]) == (4, 24)
    report = (out / "report.md").read_text()
    assert "4 subjects" in report and "figures/claim_shares.png" in report


def test_shares_agree_with_the_per_subject_tables(study):
    out, summary = study
    with open(out / "subjects.csv") as f:
        subjects = list(csv.DictReader(f))
    with open(out / "results.csv") as f:
        runs = list(csv.DictReader(f))
    assert [s["subject"] for s in subjects] == ["1", "2", "3", "4"]
    assert len(runs) == 24 and {r["subject"] for r in runs} == {"1", "2", "3", "4"}
    for c in summary["claims"]:
        k = sum(s[c["id"]] == "True" for s in subjects)
        assert (c["subjects_confirmed"], c["subjects"]) == (k, 4)
        lo, hi = c["share_ci95"]
        assert 0.0 <= lo <= k / 4 <= hi <= 1.0
    # the Γ_H taut claim per subject, recomputed from results.csv
    for s in subjects:
        taut = all(float(r["slack_fraction"]) == 0.0 for r in runs
                   if r["subject"] == s["subject"] and r["controller"] == "gamma_h")  # fmt: skip
        assert (s["gamma_h_taut"] == "True") == taut


def test_the_same_seed_gives_the_same_results(study, tmp_path):
    out, _ = study
    res = run("reproduce", "--subjects", "4", "--out", tmp_path / "again", *SHORT)
    assert res.exit_code == 0, res.output
    assert "4 subjects, 24 runs" in res.stdout
    assert (tmp_path / "again" / "results.csv").read_bytes() == (out / "results.csv").read_bytes()


@pytest.mark.parametrize("bad", ["0", "-3", "1.5", "two", ""])
def test_bad_count_names_option_value_and_rule(bad, tmp_path):
    res = run("reproduce", "--subjects", bad, "--out", tmp_path / "x")
    assert_bad_input(res, "--subjects", repr(bad), "must be a whole number >= 1")
    assert not (tmp_path / "x").exists()


def test_bag_is_refused_before_any_run(tmp_path):
    res = run("reproduce", "--subjects", "2", "--out", tmp_path / "o", "--bag", tmp_path / "b")
    assert_bad_input(res, "--bag is not available with --subjects")
    assert not (tmp_path / "o").exists()


def test_earlier_files_are_kept_without_force(study):
    out, _ = study
    before = (out / "results.csv").read_bytes()
    res = run("reproduce", "--subjects", "4", "--out", out, *SHORT)
    assert_bad_input(res, "--force")
    assert (out / "results.csv").read_bytes() == before
