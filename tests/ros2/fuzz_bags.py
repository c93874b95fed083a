"""Bags for the fuzz tests: small valid bags written with the package's own writer, and the
mutations applied to them (docs/fuzzing.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st

from aeroguide.ros2 import messages as M
from aeroguide.ros2.bag import Stream, write_streams
from aeroguide.ros2.topics import POSE_STAMPED, TWIST_STAMPED, WRENCH_STAMPED, TopicMap

TM = TopicMap()
MS = 10_000_000  # 10 ms in ns


def examples(n: int) -> int:
    """``n`` examples under the ``ci`` profile (60 by default), scaled with the loaded profile's
    ``max_examples`` (so ``HYPOTHESIS_PROFILE=long`` runs 50 n): for tests that write a bag
    per example (~0.1 s each)."""
    return max(1, n * settings.default.max_examples // 60)


def walk(n: int = 40) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """A clean walk at 0.5 m/s along x under a 3 N pull: stamps [ns] and values per role."""
    t = np.arange(n, dtype=np.int64) * MS
    s = t / 1e9
    return {
        "wrench": (t, np.tile([-3.0, 0.0, -5.0], (n, 1))),
        "handle_pose": (t, np.column_stack([0.5 * s, 0 * s, 0 * s])),
        "guidance_force": (t, np.tile([3.0, 0.0, 5.0], (n, 1))),
    }


def streams(
    data: dict[str, tuple[np.ndarray, np.ndarray]], types: dict[str, str] | None = None
) -> list[Stream]:
    """Streams of ``data`` (role → stamps, (n, 3) values), each role as ``types[role]``
    (default: its right type), logged in stamp order at ``|stamp|``."""
    right = {"wrench": WRENCH_STAMPED, "handle_pose": POSE_STAMPED}
    out = []
    for role, (t, v) in data.items():
        msgtype = (types or {}).get(role, right.get(role, WRENCH_STAMPED))
        build = {
            WRENCH_STAMPED: M.wrench_stamped,
            POSE_STAMPED: M.pose_stamped,
            TWIST_STAMPED: M.twist_stamped,
        }[msgtype]
        msgs = [build(int(ns), "world", row) for ns, row in zip(t, v, strict=True)]
        log = np.sort(np.abs(np.asarray(t, dtype=np.int64)))
        out.append(Stream.of_messages(getattr(TM, role), msgtype, log, msgs))
    return out


def write(path: Path, data, types=None) -> Path:
    """Write ``data`` (see :func:`streams`) as a bag directory at ``path``."""
    return write_streams(path, streams(data, types))


def mcap_of(bag: Path) -> Path:
    """The storage file of a bag directory."""
    (f,) = bag.glob("*.mcap")
    return f


@st.composite
def mutations(draw, size: int) -> list[tuple[str, int, int]]:
    """Byte edits of a file of ``size`` bytes: truncate, flip a bit, overwrite a span."""
    kinds = st.sampled_from(["truncate", "flip", "overwrite", "zero"])
    edits = []
    for kind in draw(st.lists(kinds, min_size=1, max_size=4)):
        pos = draw(st.integers(0, max(size - 1, 0)))
        arg = draw(st.integers(0, 255))
        edits.append((kind, pos, arg))
    return edits


def mutate(data: bytes, edits: list[tuple[str, int, int]]) -> bytes:
    """Apply :func:`mutations` edits to ``data``."""
    b = bytearray(data)
    for kind, pos, arg in edits:
        if not b:
            break
        pos %= len(b)
        if kind == "truncate":
            del b[pos:]
        elif kind == "flip":
            b[pos] ^= 1 << (arg % 8)
        elif kind == "overwrite":
            b[pos : pos + 8] = bytes([arg]) * min(8, len(b) - pos)
        else:
            b[pos : pos + arg] = bytes(min(arg, len(b) - pos))
    return bytes(b)
