"""Compilation settings shared by every compiled function.

``inner`` marks the small equations called from the simulation loops: numba inlines them
into the loop at its IR level, which removes the per-call reference counting of array
arguments (it costs more than the arithmetic of a cable or a guidance law). ``kernel`` marks
entry points called from Python. Both cache their machine code on disk, so that only the
first run after an install pays the compilation.

``error_model="numpy"``: float division follows IEEE 754 (no Python ``ZeroDivisionError``
check). The check is a branch after every division; it would split the inlined code into
blocks and defeat the pruning of reference counts. The equations guard their own divisors.
"""

from numba import njit

_OPTIONS = {"cache": True, "error_model": "numpy", "fastmath": {"contract"}}
inner = njit(inline="always", **_OPTIONS)
kernel = njit(**_OPTIONS)
parallel_kernel = njit(parallel=True, **_OPTIONS)
