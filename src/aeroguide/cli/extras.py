"""Optional extras of the CLI: say in one line what is missing and how to install it.

A command that needs an optional extra calls :func:`require_extra` before any work; when a
module of the extra cannot be imported it prints one line on stderr naming the command, the
extra and the install command, and exits with status 2 (no traceback)::

    aeroguide: error: `aeroguide node` needs the optional ros2 extra (cyclonedds is not
    installed); install it with: pip install "aeroguide[ros2]"

The install command fits how aeroguide was installed (:func:`install_command`, from the
distribution's ``direct_url.json`` of PEP 610): from a package index ``pip install
"aeroguide[ros2]"``; from a checkout the checkout's path, ``"."`` when it is the current
directory, with ``-e`` for an editable install; from a source tree on ``PYTHONPATH`` (not
installed) that tree. The argument is quoted so that zsh does not expand the brackets.

:data:`EXTRA_MODULES` lists the top-level modules of each extra; :func:`extra_of` maps a
module back to its extra, so that :func:`aeroguide.cli.main` turns an unforeseen
``ModuleNotFoundError`` of such a module into the same line.

Examples
--------
>>> install_command("ros2", {"url": "file:///src/aeroguide", "dir_info": {"editable": True}},
...                 cwd="/src/aeroguide")
'pip install -e ".[ros2]"'
>>> install_command("ros2", None)
'pip install "aeroguide[ros2]"'
>>> extra_of("cyclonedds.idl"), extra_of("numpy")
('ros2', None)
"""

from __future__ import annotations

import importlib
import json
import shlex
from pathlib import Path
from typing import Any, NoReturn
from urllib.parse import unquote, urlparse

from aeroguide.cli.common import EXIT_BAD_INPUT, fail

__all__ = [
    "EXTRA_MODULES",
    "extra_of",
    "install_command",
    "missing_extra",
    "missing_extra_message",
    "require_extra",
]

EXTRA_MODULES: dict[str, tuple[str, ...]] = {
    "ros2": ("rosbags", "cyclonedds", "mcap", "mcap_ros2"),
    "viz": ("foxglove",),
    "video": ("imageio_ffmpeg",),
    "dask": ("dask", "distributed"),
}
"""Top-level import names of the packages of each optional extra (``pyproject.toml``)."""


def extra_of(module: str | None) -> str | None:
    """The extra whose packages provide ``module`` (a dotted import name), or ``None``."""
    root = (module or "").partition(".")[0]
    return next((extra for extra, mods in EXTRA_MODULES.items() if root in mods), None)


def _quote(arg: str) -> str:
    """Double quotes (safe for brackets in zsh and bash) unless the text needs more."""
    return f'"{arg}"' if not any(c in arg for c in '"$`\\!') else shlex.quote(arg)


def _direct_url() -> dict[str, Any] | bool | None:
    """The installed distribution's ``direct_url.json``: a dict, ``None`` (from an index) or
    ``False`` when the running code is not the installed distribution (a source tree on
    ``PYTHONPATH``)."""
    from importlib import metadata

    import aeroguide

    try:
        dist = metadata.distribution("aeroguide")
    except metadata.PackageNotFoundError:
        return False
    here = Path(aeroguide.__file__).resolve().parent
    text = dist.read_text("direct_url.json")
    info = json.loads(text) if text else None
    if isinstance(info, dict) and info.get("dir_info", {}).get("editable"):
        root = _local_path(info["url"])  # the code runs from that tree
        if root is not None and not here.is_relative_to(root.resolve()):
            return False  # installed from another tree than the one running
    elif not here.is_relative_to(Path(str(dist.locate_file(""))).resolve()):
        return False  # a copy in site-packages, but another tree runs (PYTHONPATH)
    return info


def _local_path(url: str) -> Path | None:
    parsed = urlparse(url)
    return Path(unquote(parsed.path)) if parsed.scheme == "file" else None


def _source_tree() -> Path | None:
    """The checkout holding the running package (``<root>/src/aeroguide``), if any."""
    import aeroguide

    root = Path(aeroguide.__file__).resolve().parents[2]
    return root if (root / "pyproject.toml").is_file() else None


def install_command(
    extra: str,
    direct_url: dict[str, Any] | bool | None = None,
    cwd: str | Path | None = None,
    source_tree: str | Path | None = None,
) -> str:
    """The ``pip`` command that adds ``extra`` to this installation of aeroguide.

    Parameters
    ----------
    extra : str
        Name of the extra, e.g. ``"ros2"``.
    direct_url : dict, None or False
        The distribution's ``direct_url.json`` (PEP 610): ``None`` for an install from an
        index, ``False`` when aeroguide runs from a source tree that is not installed.
    cwd : str or pathlib.Path, optional
        Current directory (default: the process's); a checkout equal to it is written ``.``.
    source_tree : str or pathlib.Path, optional
        Root of the running source tree, used when ``direct_url`` is ``False``.

    Returns
    -------
    str
        One shell command, its argument quoted for zsh and bash.

    Examples
    --------
    >>> install_command("ros2", {"url": "file:///home/me/aeroguide", "dir_info": {}}, cwd="/tmp")
    'pip install "/home/me/aeroguide[ros2]"'
    >>> install_command("ros2", False, cwd="/tmp", source_tree="/home/me/aeroguide")
    'pip install -e "/home/me/aeroguide[ros2]"'
    >>> install_command("ros2", {"url": "https://github.com/x/aeroguide.git",
    ...                          "vcs_info": {"vcs": "git", "commit_id": "abc123"}})
    'pip install "aeroguide[ros2] @ git+https://github.com/x/aeroguide.git@abc123"'
    """
    here = Path(cwd if cwd is not None else Path.cwd()).resolve()
    editable = False
    if direct_url is False:
        root: Path | None = Path(source_tree) if source_tree is not None else _source_tree()
        editable = True
    elif isinstance(direct_url, dict) and "dir_info" in direct_url:
        root = _local_path(direct_url["url"])
        editable = bool(direct_url["dir_info"].get("editable"))
    elif isinstance(direct_url, dict) and "vcs_info" in direct_url:
        vcs = direct_url["vcs_info"]
        ref = vcs.get("commit_id") or vcs.get("requested_revision")
        url = f"{vcs.get('vcs', 'git')}+{direct_url['url']}" + (f"@{ref}" if ref else "")
        return f"pip install {_quote(f'aeroguide[{extra}] @ {url}')}"
    elif isinstance(direct_url, dict) and "archive_info" in direct_url:
        root = _local_path(direct_url["url"])  # a wheel or sdist file, if it is still there
        if root is None or not root.is_file():
            root = None
    else:
        root = None
    if root is None:
        return f"pip install {_quote(f'aeroguide[{extra}]')}"
    where = "." if root.resolve() == here else str(root)
    return "pip install " + ("-e " if editable else "") + _quote(f"{where}[{extra}]")


def missing_extra_message(command: str, extra: str, module: str) -> str:
    """The one line saying that ``command`` needs ``extra`` (``module`` is absent)."""
    try:
        how = install_command(extra, _direct_url())
    except Exception:  # never let the hint itself fail: fall back to the index form
        how = install_command(extra, None)
    return (
        f"aeroguide: error: `aeroguide {command}` needs the optional {extra} extra "
        f"({module} is not installed); install it with: {how}"
    )


def missing_extra(command: str, extra: str, module: str) -> NoReturn:
    """Exit 2 with :func:`missing_extra_message` on stderr."""
    fail([missing_extra_message(command, extra, module)], EXIT_BAD_INPUT)


def require_extra(command: str, extra: str, *modules: str) -> None:
    """Exit 2 with one line unless every module of ``extra`` that ``command`` needs imports.

    Parameters
    ----------
    command : str
        The command as the user typed it, e.g. ``"node"`` or ``"simulate --bag"``.
    extra : str
        The extra of ``pyproject.toml`` that provides the modules.
    *modules : str
        Import names to check (default: every module of :data:`EXTRA_MODULES` ``[extra]``).
    """
    for module in modules or EXTRA_MODULES[extra]:
        try:
            importlib.import_module(module)
        except ImportError:
            missing_extra(command, extra, module.partition(".")[0])
