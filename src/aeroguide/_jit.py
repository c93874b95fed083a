"""Compilation settings shared by every compiled function.

``inner`` marks the small equations called from the simulation loops: numba inlines them
into the loop at its IR level, which removes the per-call reference counting of array
arguments (it costs more than the arithmetic of a cable or a guidance law). ``kernel`` marks
entry points called from Python. Both cache their machine code on disk, so that only the
first run after an install pays the compilation.
"""

from numba import njit

inner = njit(cache=True, inline="always")
kernel = njit(cache=True)
parallel_kernel = njit(cache=True, parallel=True)
