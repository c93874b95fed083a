"""Compilation settings shared by every compiled function.

``inner`` marks the small equations called from the simulation loops: numba inlines them
into the loop at its IR level, which removes the per-call reference counting of array
arguments (it costs more than the arithmetic of a cable or a guidance law). ``kernel`` marks
entry points called from Python. Both cache their machine code on disk, so that only the
first run after an install pays the compilation.

``error_model="numpy"``: float division follows IEEE 754 (no Python ``ZeroDivisionError``
check). The check is a branch after every division; it would split the inlined code into
blocks and defeat the pruning of reference counts. The equations guard their own divisors.

``fastmath={"contract"}``: multiply-adds may be fused (FMA). Results stay deterministic for
one machine and one compiled function; two functions that inline the same equation may
differ in the last bit. Where two kernels promise the same bits (a batch lane of
:mod:`aeroguide.sim.lanes` and the single run of :mod:`aeroguide.sim.kernel`), they apply the
same operations in the same order and a test checks the bits on the machine it runs on.

Stale caches: numba keys a cached function on its own source file only, but our kernels
inline equations from other files. So that editing ``model/cable.py`` cannot leave a kernel
running the old cable, :func:`drop_stale_cache` (run on import) stamps the package's source
files and deletes the package's numba cache when any of them changed since the last stamp.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from numba import njit

_PACKAGE = Path(__file__).resolve().parent
_STAMP = _PACKAGE / "__pycache__" / "numba-sources.stamp"


def _sources_digest(root: Path = _PACKAGE) -> str:
    """Digest of the path, size and modification time of every source file of the package."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        st = path.stat()
        h.update(f"{path.relative_to(root)}:{st.st_size}:{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def drop_stale_cache(root: Path = _PACKAGE, stamp: Path = _STAMP) -> bool:
    """Delete the package's numba cache files if its sources changed; return whether it did.

    Nothing happens (and ``False`` is returned) where the package folder is read-only.
    """
    try:
        digest = _sources_digest(root)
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


drop_stale_cache()

_OPTIONS = {"cache": True, "error_model": "numpy", "fastmath": {"contract"}}
inner = njit(inline="always", **_OPTIONS)
kernel = njit(**_OPTIONS)
parallel_kernel = njit(parallel=True, **_OPTIONS)
