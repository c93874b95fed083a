"""SIGTERM as a normal exit, so that a command stopped by ``kill`` cleans up after itself.

By default SIGTERM ends the process at once: a writing command stopped that way leaves its
hidden staging folder (:class:`aeroguide.io.outdir.Staging`, e.g. ``.aeroguide-staging-*/``
with a half-written ``trajectory.npz``) inside the output folder for good. Under
:func:`sigterm_exits` the signal raises :class:`Terminated` (a :class:`SystemExit` with status
143 = 128 + 15, the shell's status of a process ended by SIGTERM) in the main thread, so
context managers and ``finally`` blocks run: the staging folder and any folder this run
created are removed, the output folder keeps what it had. A command that handles SIGTERM
itself (``aeroguide node``/``plant``) installs its own handler inside.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["EXIT_STATUS", "Terminated", "sigterm_exits"]

EXIT_STATUS = 128 + signal.SIGTERM
"""Exit status of a command stopped by SIGTERM (143)."""


class Terminated(SystemExit):
    """Raised in the main thread when the process receives SIGTERM."""


def _raise(signum: int, frame: object) -> None:
    raise Terminated(EXIT_STATUS)


@contextmanager
def sigterm_exits() -> Iterator[None]:
    """Turn SIGTERM into :class:`Terminated` while the block runs (main thread only; a
    SIGTERM disposition other than the default, e.g. ignored by the parent, is kept)."""
    import threading

    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    ):
        yield
        return
    signal.signal(signal.SIGTERM, _raise)
    try:
        yield
    except Terminated:
        print("aeroguide: stopped by SIGTERM; unfinished outputs removed", file=sys.stderr)
        raise
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
