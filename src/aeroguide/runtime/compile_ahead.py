"""Compile the node's two entry points on two cores at a first run (empty compile cache).

The compiled realistic loop (:mod:`aeroguide.sim.realistic_kernel`) calls the node's
:func:`~aeroguide.runtime.streams.ingest` (with the estimators) and
:func:`~aeroguide.runtime.step.node_step`; numba compiles a callee before its caller, one
function at a time. The two are independent, so at a first run :func:`prepare_node` compiles
``node_step`` in a child process, which writes it into the compile cache, while this process
compiles ``ingest``; the loop then loads ``node_step`` from the cache. With the machine code
already cached (every later run) it only checks the cache and starts nothing. The machine code
is the same either way: the cache stores what the child compiled, and a cached function gives
the same bits as a fresh one (no ``fastmath``, :mod:`aeroguide._jit`).

``AEROGUIDE_COMPILE_AHEAD=0`` compiles everything in this process (what
``benchmarks/compile_profile.py`` needs to see every function).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from aeroguide.params import Scenario
from aeroguide.runtime import layout as L
from aeroguide.runtime.arrays import fresh_state, pack
from aeroguide.runtime.config import NodeConfig
from aeroguide.runtime.step import node_step
from aeroguide.runtime.streams import ingest

__all__ = ["child_command", "compile_node_step", "prepare_node"]

_prepared = False


def _arguments() -> tuple[tuple, tuple]:
    """Arguments of ``ingest`` and ``node_step`` of the default node on scratch arrays (the
    argument types the realistic loop and :class:`~aeroguide.runtime.GuidanceNode` use)."""
    config = NodeConfig()
    p = pack(Scenario(), config)
    streams, ns, est_state, out = fresh_state(config.estimator.method, p.est_par)
    msg = (L.WRENCH, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    ing = (streams, ns, p.par, p.ipar, est_state, p.est_par, *msg)
    step = (streams, ns, p.par, p.ipar, p.goals, p.ctheta, p.theta, 0.0, out)
    return ing, step


def _in_cache(dispatcher, args: tuple) -> bool:
    """Whether ``dispatcher``'s machine code for the types of ``args`` is loaded or cached."""
    import numba

    try:
        sig = tuple(numba.typeof(a) for a in args)
        if sig in dispatcher.overloads:
            return True
        return dispatcher._cache.load_overload(sig, dispatcher.targetctx) is not None
    except Exception:  # not compiled (NUMBA_DISABLE_JIT), or another cache interface
        return True


def prepare_node() -> None:
    """Load or compile ``ingest`` and ``node_step`` in this process, compiling ``node_step`` in
    a child process meanwhile when it is not cached yet (module docstring). Once a process."""
    global _prepared
    if _prepared:
        return
    _prepared = True
    ing, step = _arguments()
    child = None
    ahead = os.environ.get("AEROGUIDE_COMPILE_AHEAD", "1") != "0"
    if ahead and (os.cpu_count() or 1) > 1 and not _in_cache(node_step, step):
        out = subprocess.DEVNULL
        child = subprocess.Popen(child_command(), stdin=out, stdout=out, stderr=out)
    ingest(*ing)
    if child is not None:
        child.wait()  # then node_step loads from the cache (or compiles, had the child failed)
    node_step(*step)


def child_command() -> list[str]:
    """The child's command: this interpreter compiles ``node_step`` of this very package (put
    first on its path, wherever this process imported it from)."""
    root = str(Path(__file__).resolve().parents[2])
    code = (
        f"import sys; sys.path.insert(0, {root!r}); "
        f"from {__name__} import compile_node_step; compile_node_step()"
    )
    return [sys.executable, "-c", code]


def compile_node_step() -> None:
    """Load or compile ``node_step`` for the argument types of the loop (the child's work)."""
    node_step(*_arguments()[1])
