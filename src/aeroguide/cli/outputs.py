"""Output paths on the command line: the pre-flight check, ``--force``, and the messages.

Every command that writes calls :func:`preflight` for each of its output folders before any
computation, with the names it will write (:mod:`aeroguide.io.outdir` has the rule), and
:func:`refuse` when writing fails after all. A refused path ends with one line on stderr and
exit status 2; a collision names ``--force``. Light on purpose (standard library only).

Examples
--------
>>> import tempfile, pathlib, typer
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = (d / "run.json").write_text("{}")
>>> try:
...     preflight("--out", d, files=["run.json"], force=False)
... except typer.Exit as e:
...     e.exit_code
2
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import NoReturn

from aeroguide.cli.common import fail
from aeroguide.io.outdir import (
    OutputPathError,
    check_output,
    describe_os_error,
    format_size,
    show,
    tree_size,
)

__all__ = ["WRITE_ERRORS", "bags_line", "preflight", "refuse", "tree_size"]

WRITE_ERRORS = (OSError, OutputPathError)
"""What a writer raises for a path it cannot write (catch, then :func:`refuse`)."""

FORCE_HINT = (
    "rerun with --force to replace what aeroguide wrote there (nothing else is touched), or "
    "choose another folder"
)


def preflight(
    option: str,
    path: str | os.PathLike[str],
    files: Iterable[str] = (),
    bags: Iterable[str] = (),
    *,
    force: bool,
    apart: Iterable[str | os.PathLike[str] | None] = (),
) -> None:
    """Exit 2 with one line unless ``files`` and ``bags`` can be written into ``path``.

    ``apart``: the command's other output folders (``None`` for an unused option); a bag
    folder ``path`` (``bags=["."]``) may neither be one of them nor hold one. An empty
    ``path`` (an unset shell variable; :func:`aeroguide.cli.options.output_path` keeps it
    empty) is refused rather than taken for the current folder.
    """
    if os.fspath(path) == "":
        fail([f"aeroguide: error: {option}: the path is empty (an unset shell variable?); "
              f"give a folder, e.g. {option} results"])  # fmt: skip
    here = Path(path).absolute()
    for other in apart:
        if other is not None and here in (o := Path(other).absolute(), *o.parents):
            fail([f"aeroguide: error: {option}: {show(Path(path))} would hold the other "
                  f"results ({show(Path(other))}); a bag needs a folder of its own"])  # fmt: skip
    try:
        check_output(path, files, bags, overwrite=force)
    except OutputPathError as exc:
        refuse(option, path, exc)


def refuse(option: str, path: str | os.PathLike[str], exc: Exception) -> NoReturn:
    """Exit 2 with one line for an :class:`OutputPathError` or :class:`OSError` of ``path``."""
    if isinstance(exc, OutputPathError):
        line = f"{exc}; {FORCE_HINT}" if exc.collision else str(exc)
    elif isinstance(exc, OSError):
        line = f"cannot write into {show(Path(path))}: {describe_os_error(exc)}"
    else:
        line = str(exc)
    fail([f"aeroguide: error: {option}: {line}"])


def bags_line(path: str | os.PathLike[str], size: int, count: int = 1) -> str:
    """Where bags went and their total size [bytes], e.g. ``12 bags written to out/ (23 MB)``.

    Examples
    --------
    >>> bags_line("out", 22_912_000, 12)
    '12 bags written to out/ (22.9 MB)'
    """
    where = show(Path(path))
    if count == 1:
        return f"bag written to {where} ({format_size(size)})"
    return f"{count} bags written to {where.rstrip('/')}/ ({format_size(size)})"


def written_lines(outputs: dict) -> list[str]:
    """The console lines for a run's ``outputs`` (name → path; ``"bag"`` and ``"bag_bytes"``
    for a bag): where the files went, and where the bag went and its size."""
    lines = []
    files = {k: p for k, p in outputs.items() if not k.startswith("bag")}
    if files:
        where = Path(next(iter(files.values()))).parent
        names = ", ".join(Path(p).name for p in files.values())
        lines.append(f"results written to {where}{'/' if str(where)[-1:] != '/' else ''}: {names}")
    if "bag" in outputs:
        lines.append(bags_line(outputs["bag"], outputs["bag_bytes"]))
    return lines
