"""Compilation settings shared by every compiled function.

``inner`` marks the small equations called from the simulation loops: numba inlines them
into the loop at its IR level, which removes the per-call reference counting of array
arguments (it costs more than the arithmetic of a cable or a guidance law). ``kernel`` marks
entry points called from Python. Both cache their machine code on disk, so that only the
first run after an install pays the compilation.

``error_model="numpy"``: float division follows IEEE 754 (no Python ``ZeroDivisionError``
check). The check is a branch after every division; it would split the inlined code into
blocks and defeat the pruning of reference counts. The equations guard their own divisors.

No ``fastmath`` (not even ``contract``): every multiply and add is rounded as written, so a
compiled function gives the same bits whether numba compiled it in this process or loaded it
from the cache, and whatever it was inlined into. With ``contract`` (fused multiply-adds),
LLVM's fusion choices differed between a fresh compile and a cached one: the same population
study gave different last bits on its first and second run, and a Dask worker (loading the
cache) differed from the process that compiled. It cost ~10 % of speed; the bits are worth it.
Where two kernels promise the same bits (a batch lane of :mod:`aeroguide.sim.lanes` and the
single run of :mod:`aeroguide.sim.kernel`, the node and the realistic loop), they apply the
same operations in the same order and a test checks the bits.

Stale caches: numba keys a cached function on its own source file only, but our kernels
inline equations from other files. So that editing ``model/cable.py`` cannot leave a kernel
running the old cable, :func:`drop_stale_cache` (run on import) stamps the contents of the
package's source files and deletes the package's numba cache when any of them changed since
the last stamp. Only the tiers that hold compiled code or what it reads (``sim`` and below,
see ``docs/conventions.md``) are stamped: by the layer rule they import nothing from
:data:`UNCOMPILED`, so editing the CLI, the outputs or the ROS 2 package keeps the cache,
and so does a checkout that changes modification times but not contents. Wherever else
numba caches (``NUMBA_CACHE_DIR``, its user-wide folder), :func:`use_stamped_cache` puts the
same digest in the stamp of each of the package's cached functions.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from numba import njit

_PACKAGE = Path(__file__).resolve().parent
_STAMP = _PACKAGE / "__pycache__" / "numba-sources.stamp"


UNCOMPILED = ("cli", "experiments", "io", "plots", "ros2")
"""Subpackages (tiers above ``sim``) that no compiled function reads: not stamped."""


def _sources_digest(root: Path = _PACKAGE) -> str:
    """Digest of the path and contents of every source file of the package that compiled
    code may read (not under :data:`UNCOMPILED`)."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[0] in UNCOMPILED:
            continue
        h.update(f"{rel.as_posix()}\n".encode())
        h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


def drop_stale_cache(
    root: Path = _PACKAGE, stamp: Path = _STAMP, digest: str | None = None
) -> bool:
    """Delete the package's numba cache files if its sources changed; return whether it did.

    Nothing happens (and ``False`` is returned) where the package folder is read-only.
    ``digest``: :func:`_sources_digest` of ``root`` when already computed.
    """
    try:
        digest = digest or _sources_digest(root)
        if stamp.is_file() and stamp.read_text() == digest:
            return False
        for pattern in ("*.nbi", "*.nbc"):
            for cached in root.rglob(f"__pycache__/{pattern}"):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(digest)
        os.replace(tmp, stamp)
        return True
    except OSError:
        return False


_DIGEST = _sources_digest()
drop_stale_cache(digest=_DIGEST)


def _stamped_locators(digest: str = _DIGEST) -> list[type]:
    """numba's cache locators for the package's own functions, with the digest of
    :func:`_sources_digest` in every source stamp (see :func:`use_stamped_cache`)."""
    from numba.core import caching

    def stamped(base: type) -> type:
        class Locator(base):
            @classmethod
            def from_function(cls, py_func, py_file):
                if not Path(py_file).resolve().is_relative_to(_PACKAGE):
                    return None  # another package's function: numba's own locators
                return super().from_function(py_func, py_file)

            def get_source_stamp(self):
                return (super().get_source_stamp(), digest)

            @classmethod
            def get_suitable_cache_subpath(cls, py_file):
                # by the path in the package, not on the disk: another install of the same
                # sources (a new virtual environment) finds the machine code
                rel = Path(py_file).resolve().parent.relative_to(_PACKAGE.parent)
                return f"aeroguide-{digest[:16]}/{rel.as_posix()}"

        Locator.__name__ = Locator.__qualname__ = f"Aeroguide{base.__name__.lstrip('_')}"
        return Locator

    names = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
    return [stamped(getattr(caching, n, None) or getattr(caching, f"_{n}")) for n in names]


def use_stamped_cache() -> None:
    """Make numba's cache of the package's functions safe wherever it is, and shared by
    installs of the same sources.

    numba stamps a cached function with its own source file only (its contents in recent
    versions, its modification time in older ones), but our kernels inline equations from
    other files. :func:`drop_stale_cache` covers the cache in the package's folder; the
    locators installed here cover every place numba may cache (``NUMBA_CACHE_DIR``, the
    package folder, the user-wide ``~/.cache`` folder for a read-only install): the stamp of
    each of the package's functions also holds the digest of the sources compiled code may
    read, so a cache written by other sources is never loaded. With ``NUMBA_CACHE_DIR`` (and
    in the user-wide folder) the package's files go under ``aeroguide-<digest>/<subpackage>``,
    named by the digest and the path inside the package rather than the folder it is
    installed in: a reinstall, an upgrade that changes no compiled source, or another
    virtual environment with the same sources loads the machine code instead of compiling
    it again (``docs/conventions.md``, compile cache).
    """
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    if not any(c.__name__.startswith("Aeroguide") for c in impl._locator_classes):
        impl._locator_classes[:0] = _stamped_locators()


use_stamped_cache()

_OPTIONS = {"cache": True, "error_model": "numpy"}
inner = njit(inline="always", **_OPTIONS)
leaf = njit(**_OPTIONS)
"""For tiny helpers of scalars and tuples called many times from the inlined equations
(``model.layout.mat3_vec``): compiled as functions, which LLVM then inlines into the loop
(same machine code, vectorised alike), instead of an IR-level inline at every call site,
which costs compilation time. Also for larger functions called from one compiled loop at a
low rate (the estimators' ``*_update``, 100 Hz in the node's ``ingest``): compiled once
instead of being inlined, with every function they inline, at each level of the callers."""
kernel = njit(**_OPTIONS)
parallel_kernel = njit(parallel=True, **_OPTIONS)


def _generated(name: str, source: str):
    """Compile ``source`` (defining ``name``) into an ``inner`` function; not cached on its
    own (it has no file), it is cached as part of every kernel it is inlined into."""
    namespace: dict = {}
    exec(compile(source, f"<aeroguide._jit generated {name}>", "exec"), namespace)
    return njit(inline="always", **{**_OPTIONS, "cache": False})(namespace[name])


def unrolled_tuple(name: str, params: str, item: str, n: int):
    """An ``inner`` function ``name(params)`` returning the ``n``-tuple of ``item`` for
    ``i = 0..n-1`` (``item`` is a format string in ``{i}``), generated from the size.

    Tuples of the compiled loops are indexed by constants only (a loop over a tuple compiles
    to a switch), so code that moves a layout's ``n`` fields into a tuple is unrolled; this
    writes it for any ``n`` instead of by hand.

    Examples
    --------
    >>> import numpy as np
    >>> get3 = unrolled_tuple("get3", "a, r", "a[r + {i}]", 3)
    >>> get3(np.arange(5.0), 1)
    (1.0, 2.0, 3.0)
    """
    items = ", ".join(item.format(i=i) for i in range(n))
    return _generated(name, f"def {name}({params}):\n    return ({items},)\n")


def unrolled_stores(name: str, params: str, statement: str, n: int):
    """An ``inner`` function ``name(params)`` running ``statement`` for ``i = 0..n-1``,
    unrolled (``statement`` is a format string in ``{i}``), as :func:`unrolled_tuple`.

    Examples
    --------
    >>> import numpy as np
    >>> put2 = unrolled_stores("put2", "a, t", "a[{i}] = t[{i}]", 2)
    >>> a = np.zeros(2); put2(a, (4.0, 5.0)); a.tolist()
    [4.0, 5.0]
    """
    body = "".join(f"    {statement.format(i=i)}\n" for i in range(n))
    return _generated(name, f"def {name}({params}):\n{body}")
