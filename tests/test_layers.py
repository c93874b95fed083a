"""The package's import layering (docs/conventions.md, "Style"): every import between
subpackages points down the tiers, so nothing low (an equation, a parameter) can ever depend
on something high (a simulator, a transport, the CLI). Function-level imports count too."""

import ast
from pathlib import Path

import aeroguide

PACKAGE = Path(aeroguide.__file__).resolve().parent

TIER = {
    "params": 0,
    "state": 0,
    "_jit": 0,
    "layout": 0,
    "metrics_table": 0,
    "sensor_table": 1,
    "model": 1,
    "control": 2,
    "estimation": 2,
    "realism": 3,
    "analysis": 3,
    "runtime": 3,
    "sim": 4,
    "plots": 5,
    "io": 6,
    "ros2": 7,
    "experiments": 8,
    "cli": 9,
}
"""Tier of each top-level module or subpackage; an import must go to a lower tier."""


def _subpackage(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "aeroguide" else None


def _imports(path: Path) -> list[tuple[int, str]]:
    """``(line, target subpackage)`` of every ``aeroguide.*`` import in a file."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "aeroguide":  # `from aeroguide import x`: x is the target
                out += [(node.lineno, a.name) for a in node.names]
            elif (sub := _subpackage(node.module)) is not None:
                out.append((node.lineno, sub))
        elif isinstance(node, ast.Import):
            out += [(node.lineno, s) for a in node.names if (s := _subpackage(a.name))]
    return out


def _violations() -> list[str]:
    bad = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel == Path("__init__.py"):
            continue  # the package root re-exports the public API from every tier
        source = rel.parts[0].removesuffix(".py")
        assert source in TIER, f"{rel}: give {source!r} a tier in TIER"
        for line, target in _imports(path):
            if target in ("__version__", source):
                continue
            if target not in TIER:
                bad.append(f"{rel}:{line} imports unknown aeroguide.{target}")
            elif TIER[target] >= TIER[source]:
                bad.append(f"{rel}:{line}: {source} (tier {TIER[source]}) imports {target} "
                           f"(tier {TIER[target]})")  # fmt: skip
    return bad


def test_imports_point_down_the_tiers():
    assert _violations() == []


def test_the_check_sees_function_level_imports(tmp_path, monkeypatch):
    # The rule is only as good as the scan: a lazy upward import must be caught.
    pkg = tmp_path / "aeroguide"
    (pkg / "model").mkdir(parents=True)
    (pkg / "model" / "bad.py").write_text("def f():\n    from aeroguide.cli import app\n")
    monkeypatch.setattr(__import__(__name__), "PACKAGE", pkg)
    assert _violations() == ["model/bad.py:2: model (tier 1) imports cli (tier 9)"]
