"""Output folders: one rule for every function and command that writes results.

A writer never deletes or overwrites a file or folder it did not create in this run, unless
it is asked to (``overwrite=True``; ``--force`` on the command line), and then it replaces
only its own output names:

- **Entries.** A writer declares, before it writes, the names it will create inside its
  target folder: *files* (``run.json``, ``figures/damping.png``) and *bag folders* (a ROS 2
  bag: a folder holding ``metadata.yaml`` and ``*.mcap`` files; ``"."`` is the target
  folder itself). Nothing else in the target is looked at or touched.
- **Check** (:func:`check_output`, cheap, run by the commands before any computation): the
  target is a folder or can be created (no file in the way, the nearest existing folder is
  writable, found by creating and removing a hidden probe folder), and no entry collides.
  A *collision* is an existing file of one of the entry names, or a bag folder that already
  holds a bag; ``overwrite`` allows both. Never allowed: a folder where a file is to go, and
  a bag folder holding anything but ``metadata.yaml`` and ``*.mcap`` files (the message names
  the foreign file).
- **Staging** (:class:`Staging`): the entries are written into a hidden folder
  ``.aeroguide-staging-*`` inside the target and moved into place (:func:`os.replace`, atomic
  per entry, in the declared order, so the last entry, a metadata file, appearing means the
  others are complete) only when all were written. Replaced entries are kept aside until
  the end, so a failure while moving puts them back. On any failure (or ``Ctrl-C``) only what
  this run created is removed: the staging folder, and the folders made for the target if
  they are empty.
- **Modes.** Folders and files get the usual modes of the process umask (``0o777 & ~umask``,
  ``0o666 & ~umask``), including bag folders (which ``rosbags`` creates ``0o755``).

:class:`OutputPathError` (a :class:`ValueError`) reports a refused target in plain words;
:func:`describe_os_error` turns an :class:`OSError` into words without temporary names.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp()) / "out"
>>> with Staging(d, files=["a.txt"]) as st:
...     _ = st.file("a.txt").write_text("one")
>>> sorted(p.name for p in d.iterdir())
['a.txt']
>>> check_output(d, files=["a.txt"])
Traceback (most recent call last):
...
aeroguide.io.outdir.OutputPathError: ... already has a.txt (from an earlier run?)
>>> with Staging(d, files=["a.txt"], overwrite=True) as st:
...     _ = st.file("a.txt").write_text("two")
>>> (d / "a.txt").read_text()
'two'
"""

from __future__ import annotations

import errno
import os
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType

__all__ = [
    "OutputPathError",
    "Staging",
    "check_output",
    "describe_os_error",
    "format_size",
    "is_bag_file",
    "show",
    "tree_size",
    "umask",
]

STAGING_PREFIX = ".aeroguide-staging-"
"""Name prefix of the hidden staging folder inside a target (removed at the end)."""


class OutputPathError(ValueError):
    """An output target refused before anything is written (the message says why).

    Attributes
    ----------
    collision : bool
        The target holds entries of the names to write: ``overwrite=True`` (``--force``)
        would replace them.
    """

    def __init__(self, message: str, *, collision: bool = False) -> None:
        super().__init__(message)
        self.collision = collision


_WORDS = {
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.EROFS: "the file system is read-only",
    errno.ENOSPC: "no space left on the device",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.ENOTDIR: "a part of the path is a file, not a folder",
    errno.EISDIR: "a folder is in the way of a file",
    errno.ENOENT: "a folder on the path does not exist",
    errno.ENAMETOOLONG: "a name on the path is too long",
    errno.ELOOP: "too many symbolic links on the path",
    errno.EBUSY: "the folder is in use",
    errno.EIO: "the device reported an input/output error",
}


def describe_os_error(exc: OSError) -> str:
    """The reason of an :class:`OSError` in words, without file names (no temporary names).

    Examples
    --------
    >>> describe_os_error(PermissionError(errno.EACCES, "Permission denied", "/x/.tmp-1"))
    'permission denied'
    """
    if exc.errno in _WORDS:
        return _WORDS[exc.errno]
    return (exc.strerror or str(exc) or type(exc).__name__).lower()


def show(path: Path) -> str:
    """A path as the user gave it; the current folder as its absolute name."""
    return str(Path.cwd()) if str(path) in ("", ".") else str(path)


def umask() -> int:
    """The process umask, read without changing it where the OS allows."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def is_bag_file(name: str) -> bool:
    """Whether a file name is one a ROS 2 bag writer writes (``metadata.yaml``, ``*.mcap``)."""
    return name == "metadata.yaml" or name.endswith(".mcap")


def tree_size(path: str | os.PathLike[str]) -> int:
    """Total size [bytes] of the files under ``path`` (or of the file ``path``)."""
    p = Path(path)
    if p.is_file():
        return p.stat().st_size
    return sum(f.stat().st_size for f in p.rglob("*") if f.is_file() and not f.is_symlink())


def format_size(n: int) -> str:
    """A size in bytes in decimal units, e.g. ``'428 MB'``.

    Examples
    --------
    >>> format_size(999), format_size(12_345), format_size(428_000_000)
    ('999 B', '12.3 kB', '428 MB')
    """
    size = float(n)
    for unit in ("B", "kB", "MB", "GB"):
        if size < 999.5 or unit == "GB":
            return f"{size:.0f} {unit}" if unit == "B" or size >= 100 else f"{size:.3g} {unit}"
        size /= 1000.0
    return f"{size:.3g} TB"  # pragma: no cover - unreachable


def _listing(names: list[str], limit: int = 4) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")


def _nearest_existing(path: Path) -> Path:
    """The nearest existing ancestor of ``path`` (``path`` itself if it exists)."""
    p = path.absolute()
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def _probe(folder: Path) -> None:
    """Create and remove a hidden folder in ``folder``; raise OutputPathError if we cannot."""
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".aeroguide-probe-", dir=folder))
    except OSError as exc:
        # ``folder`` exists: ENOENT here means it refuses new entries (e.g. /proc, /sys)
        why = "it accepts no new entries" if exc.errno == errno.ENOENT else describe_os_error(exc)
        raise OutputPathError(
            f"cannot write into {show(folder)}: the folder is not writable ({why})"
        ) from None


def _bag_conflicts(folder: Path) -> tuple[str | None, bool]:
    """(foreign entry or None, holds a bag) of an existing would-be bag folder."""
    if not folder.is_dir():
        return folder.name, False
    content = [c for c in os.listdir(folder) if not c.startswith(STAGING_PREFIX)]
    foreign = [c for c in sorted(content) if not is_bag_file(c) or (folder / c).is_dir()]
    return (foreign[0] if foreign else None), bool(content)


def check_output(
    path: str | os.PathLike[str],
    files: Iterable[str] = (),
    bags: Iterable[str] = (),
    *,
    overwrite: bool = False,
) -> None:
    """Check that ``files`` and ``bags`` can be written into the folder ``path``.

    See the module notes for the rule. Nothing is created (the probe folder is removed).

    Parameters
    ----------
    path : path-like
        Target folder; it and missing parents may be created by the writer.
    files : iterable of str
        Relative file names the writer creates, e.g. ``"figures/damping.png"``.
    bags : iterable of str
        Relative names of bag folders it creates; ``"."`` is ``path`` itself.
    overwrite : bool
        Allow replacing existing entries of these names.

    Raises
    ------
    OutputPathError
        With ``collision=True`` if only ``overwrite`` is missing.
    """
    target = Path(path)
    files, bags = list(files), list(bags)
    base = _nearest_existing(target)
    if not base.is_dir():
        if base == target.absolute():
            raise OutputPathError(f"{show(target)} is a file, not a folder")
        raise OutputPathError(f"cannot create {show(target)}: {base} is a file, not a folder")
    _probe(base)
    if base != target.absolute():
        return  # a new folder: nothing in it can collide
    taken: list[str] = []
    for name in files:
        q = target / name
        parent = _nearest_existing(q.parent)
        if not parent.is_dir():
            raise OutputPathError(f"{parent} is a file; aeroguide writes a folder there")
        if q.is_dir():
            raise OutputPathError(f"{q} is a folder; aeroguide writes a file there")
        if os.path.lexists(q):
            taken.append(name)
    for name in bags:
        q = target / name
        if not os.path.lexists(q):
            continue
        foreign, holds_bag = _bag_conflicts(q)
        where = show(q) if name != "." else show(target)
        if foreign is not None:
            raise OutputPathError(
                f"{where} holds {foreign}, which a ROS 2 bag writer does not write; a bag "
                "needs a folder of its own (new, empty, or holding only a bag)"
            )
        if holds_bag:
            taken.append("a bag" if name == "." else f"{name}/")
    if taken and not overwrite:
        raise OutputPathError(
            f"{show(target)} already has {_listing(taken)} (from an earlier run?)", collision=True
        )


class Staging:
    """Write the entries of one target all or nothing (see the module notes).

    Use as a context manager: entering checks the target (:func:`check_output`), creates it
    and the hidden staging folder; write each entry at :meth:`file` / :meth:`bag`; leaving
    without an exception moves the entries into place, leaving with one removes what this run
    created. :attr:`paths` then maps each entry to its final path.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        files: Iterable[str] = (),
        bags: Iterable[str] = (),
        *,
        overwrite: bool = False,
    ) -> None:
        self.target = Path(path)
        self.files, self.bags = list(files), list(bags)
        self.overwrite = overwrite
        self.paths: dict[str, Path] = {}
        self._created: list[Path] = []
        self._stage: Path | None = None

    # -- entering: check, create, stage
    def __enter__(self) -> Staging:
        check_output(self.target, self.files, self.bags, overwrite=self.overwrite)
        missing = []
        p = self.target.absolute()
        while not os.path.lexists(p):
            missing.append(p)
            p = p.parent
        try:
            for folder in reversed(missing):
                folder.mkdir()
                self._created.append(folder)
            self._stage = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=self.target))
        except BaseException:
            self._remove_created()
            raise
        return self

    def file(self, name: str) -> Path:
        """Where to write the file entry ``name`` (its staging folders exist)."""
        if name not in self.files:
            raise KeyError(f"{name!r} is not a declared file entry")
        p = self._staged(name)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def bag(self, name: str = ".") -> Path:
        """Where to write the bag folder entry ``name``: a path that does not exist yet, named
        like the final folder (rosbags names the storage file after its folder)."""
        if name not in self.bags:
            raise KeyError(f"{name!r} is not a declared bag entry")
        p = self._staged(name)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def _staged(self, name: str) -> Path:
        assert self._stage is not None, "use Staging as a context manager"
        if name == ".":
            return self._stage / "bag" / (self.target.absolute().name or "bag")
        return self._stage / "new" / name

    # -- leaving: commit or roll back
    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        assert self._stage is not None
        try:
            if exc_type is None:
                self._commit()
        except BaseException:
            shutil.rmtree(self._stage, ignore_errors=True)
            self._remove_created()
            raise
        shutil.rmtree(self._stage, ignore_errors=True)
        if exc_type is not None:
            self._remove_created()

    def _commit(self) -> None:
        """Move every entry into place; on failure undo the moves (old entries restored)."""
        assert self._stage is not None
        aside = self._stage / "replaced"
        moves: list[list] = []  # [final path, its old version set aside or None, moved in]
        mode = 0o777 & ~umask()

        def move(src: Path, final: Path, old_aside: Path | None) -> None:
            moves.append([final, None, False])
            if os.path.lexists(final):
                assert old_aside is not None
                moves[-1][1] = self._set_aside(final, old_aside)
            os.replace(src, final)
            moves[-1][2] = True

        try:
            for name in self.files:
                final = self.target / name
                for folder in reversed([*final.relative_to(self.target).parents][:-1]):
                    if not (self.target / folder).is_dir():
                        (self.target / folder).mkdir()
                        self._created.append(self.target / folder)
                move(self._staged(name), final, aside / name)
                self.paths[name] = final
            for name in self.bags:
                staged = self._staged(name)
                final = self.target / name if name != "." else self.target
                if not os.path.lexists(final):
                    staged.chmod(mode)
                    move(staged, final, None)
                else:
                    for f in sorted(os.listdir(final)):
                        if is_bag_file(f):  # a bag replaced as a whole (overwrite)
                            moves.append([final / f, None, False])
                            moves[-1][1] = self._set_aside(final / f, aside / name / f)
                    for f in sorted(os.listdir(staged)):
                        move(staged / f, final / f, None)
                self.paths[name] = final
        except BaseException:
            for final, old, moved in reversed(moves):
                if moved:
                    shutil.rmtree(final) if final.is_dir() else final.unlink(missing_ok=True)
                if old is not None:
                    os.replace(old, final)
            raise

    def _set_aside(self, final: Path, aside: Path) -> Path:
        if not self.overwrite:  # appeared after the check
            raise OutputPathError(f"{final} appeared while writing", collision=True)
        aside.parent.mkdir(parents=True, exist_ok=True)
        os.replace(final, aside)
        return aside

    def _remove_created(self) -> None:
        """Remove the folders this run created, if they are empty (deepest first)."""
        for folder in reversed(self._created):
            try:
                folder.rmdir()
            except OSError:
                pass
        self._created.clear()
