"""How the CLI fits a terminal (80 columns and up): help pages and tables.

- :class:`Command` and :class:`Group` (set on every command of the app by :func:`finish`):
  help paragraphs are joined into one line each, so that the terminal rewraps them instead
  of keeping the docstring's hard line breaks (a paragraph that starts with ``\\b``, or a
  list of ``- `` items, keeps its lines), and a flag shows no value placeholder (typer's
  ``<bool>`` invites ``--json true``: flags take no value, and a word such as ``true``
  after a flag that ends up as an extra argument says so); a required argument shows as
  ``BAG`` in the usage line, not typer's ``{BAG}``.
- :func:`fit_tables` (a render hook of :func:`aeroguide.cli.common.console`): every rich
  table wraps its cells at spaces, keeping names and numbers whole wherever the columns'
  longest words fit side by side and folding them otherwise, instead of cutting them to
  ``hu…``.

Examples
--------
>>> print(unwrap_help("First line\\ncontinued.\\n\\nSecond\\nparagraph.\\n\\n- a\\n- b"))
First line continued.
<BLANKLINE>
Second paragraph.
<BLANKLINE>
- a
- b
"""

from __future__ import annotations

import inspect
import itertools
from typing import TYPE_CHECKING, Any

import typer
from typer.core import TyperCommand, TyperGroup

if TYPE_CHECKING:
    from rich.console import Console
    from rich.table import Table

__all__ = ["Command", "Group", "finish", "fit_table", "fit_tables", "unwrap_help"]


def unwrap_help(text: str | None) -> str | None:
    """Join the lines of each paragraph of a help text (see the module notes)."""
    if not text:
        return text
    out = []
    for para in inspect.cleandoc(text).split("\n\n"):
        lines = para.splitlines()
        keep = para.startswith("\b") or all(ln.lstrip().startswith(("- ", "* ")) for ln in lines)
        out.append(para if keep else " ".join(ln.strip() for ln in lines))
    return "\n\n".join(out)


def _flags_without_placeholder(params: list[Any]) -> list[Any]:
    for p in params:
        if getattr(p, "is_flag", False) and getattr(p, "metavar", None) is None:
            p.metavar = ""  # typer shows the metavar instead of the type (<bool>)
    return params


class Command(TyperCommand):
    """A typer command whose help fits the terminal (see the module notes)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs["help"] = unwrap_help(kwargs.get("help"))
        super().__init__(*args, **kwargs)

    def get_params(self, ctx: Any) -> list[Any]:
        return _flags_without_placeholder(super().get_params(ctx))

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        from aeroguide.cli.common import _BOOLS, FLAG_VALUE_HINT

        UsageError = typer.BadParameter.__base__  # click's UsageError, in typer's own click

        given = list(args)  # click consumes args
        try:
            return super().parse_args(ctx, args)
        except UsageError as exc:  # e.g. `reproduce --json true`: "unexpected extra"
            flags = {
                o
                for p in self.params
                if getattr(p, "is_flag", False)
                for o in (*p.opts, *getattr(p, "secondary_opts", ()))
            }
            if "unexpected extra" in exc.message and any(
                a in flags and b.lower() in _BOOLS for a, b in itertools.pairwise(given)
            ):
                exc.message = f"{exc.message} {FLAG_VALUE_HINT}"
            raise

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        # typer writes a required argument as {BAG}; the usage convention is a bare BAG
        pieces = super().collect_usage_pieces(ctx)
        return [p[1:-1] if p[:1] == "{" and p[-1:] == "}" else p for p in pieces]


class Group(TyperGroup):
    """A typer command group whose help fits the terminal (see the module notes)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs["help"] = unwrap_help(kwargs.get("help"))
        super().__init__(*args, **kwargs)

    def get_params(self, ctx: Any) -> list[Any]:
        return _flags_without_placeholder(super().get_params(ctx))


def finish(app: typer.Typer) -> None:
    """Use :class:`Command` and :class:`Group` for ``app``, its commands and sub-groups."""
    app.info.cls = Group
    for info in app.registered_commands:
        if info.cls is None or info.cls is TyperCommand:
            info.cls = Command
    for group in app.registered_groups:
        if group.typer_instance is not None:
            finish(group.typer_instance)


def fit_table(table: Table, console: Console) -> Table:
    """Let ``table`` wrap to the console's width with every word whole when that is possible.

    Each column gets at least its longest word (a name, a number) and shares the remaining
    width in proportion to how much longer its longest line is; only when the longest words
    cannot stand side by side do cells fold inside words. Never truncated to ``…``.
    """
    from rich.measure import Measurement

    cols = table.columns
    for col in cols:
        col.no_wrap = False
        col.overflow = "fold"
    n = len(cols)
    pad = (table.padding[1] + table.padding[3]) * n if table.padding else 0
    edges = ((2 if table.show_edge else 0) + n - 1 if table.box else 0) + pad
    avail = console.width - edges
    lo, hi = [], []
    for col in cols:
        sizes = [Measurement.get(console, console.options, c) for c in (col.header, *col.cells)]
        lo.append(max(m.minimum for m in sizes))
        hi.append(max(m.maximum for m in sizes))
    if sum(hi) <= avail or sum(lo) > avail or any(c.width is not None for c in cols):
        return table  # fits as it is, or only folding can fit it
    spare, slack = avail - sum(lo), [h - w for w, h in zip(lo, hi, strict=True)]
    total = sum(slack)
    widths = [w + spare * s // total for w, s in zip(lo, slack, strict=True)]
    for col, w in zip(cols, widths, strict=True):
        col.width = w
    return table


def fit_tables(console: Console) -> Console:
    """Make every table that ``console`` prints wrap to its width (:func:`fit_table`)."""
    from rich.console import RenderHook
    from rich.table import Table

    class _Fit(RenderHook):
        def process_renderables(self, renderables: list[Any]) -> list[Any]:
            for r in renderables:
                if isinstance(r, Table):
                    fit_table(r, console)
            return renderables

    console.push_render_hook(_Fit())
    return console
