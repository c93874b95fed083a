"""Named layouts of the flat arrays the compiled kernels read and write.

A layout is declared once, as an ordered list of named fields with their sizes; every offset
is derived from that list, and nothing else in the package numbers an entry by hand::

    THETA = Layout("theta", [("m_h", 1), ("g", 1), ("b_h", 9)])
    TH_M_H = THETA.offset("m_h")     # 0
    TH_B_H0 = THETA.offset("b_h")    # 2, the first of its 9 entries
    N_THETA = THETA.size             # 11

The offsets are plain module-level ``int`` constants: numba freezes a global ``int`` into the
compiled code as a literal, so ``theta[TH_M_H]`` compiles exactly as ``theta[0]`` would (no
load of the offset, and tuples indexed by it stay statically indexed: see
``docs/conventions.md``, "Named layouts"). A packer fills an array through
:meth:`Layout.pack`, which refuses a missing, unknown or wrongly sized field, so a packer
cannot leave an entry unset or write one twice.

Examples
--------
>>> lay = Layout("demo", [("a", 1), ("b", 3)])
>>> lay.offset("b"), lay.size, lay.slice("b")
(1, 4, slice(1, 4, None))
>>> lay.pack({"a": 2.0, "b": [1.0, 2.0, 3.0]}).tolist()
[2.0, 1.0, 2.0, 3.0]
>>> lay.pack({"a": 2.0})
Traceback (most recent call last):
...
ValueError: layout 'demo': packer leaves field(s) ['b'] unset
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["Layout"]


class Layout:
    """An ordered list of named fields of a flat array, with the offsets derived from it.

    Parameters
    ----------
    name : str
        What the array is called (for messages).
    fields : sequence of (str, int)
        Field names and sizes (entries), in storage order; names unique, sizes ≥ 1.
    dtype : numpy dtype, default float
        Element type of a packed array (``np.int64`` for codes and indices).
    """

    def __init__(self, name: str, fields: Sequence[tuple[str, int]], dtype=float) -> None:
        self.name = name
        self.dtype = np.dtype(dtype)
        offsets: dict[str, int] = {}
        sizes: dict[str, int] = {}
        at = 0
        for field, size in fields:
            if field in offsets:
                raise ValueError(f"layout {name!r}: field {field!r} declared twice")
            if not (isinstance(size, int) and size >= 1):
                raise ValueError(f"layout {name!r}: field {field!r} has size {size!r}, not ≥ 1")
            offsets[field], sizes[field] = at, size
            at += size
        self._offsets, self._sizes = offsets, sizes
        self.size = at
        """Number of entries of the array."""

    @property
    def fields(self) -> tuple[tuple[str, int], ...]:
        """``(name, size)`` of every field, in storage order."""
        return tuple(self._sizes.items())

    def offset(self, field: str) -> int:
        """First entry of ``field``."""
        try:
            return self._offsets[field]
        except KeyError:
            raise KeyError(f"layout {self.name!r} has no field {field!r}") from None

    def field_size(self, field: str) -> int:
        """Number of entries of ``field``."""
        self.offset(field)
        return self._sizes[field]

    def slice(self, field: str) -> slice:
        """The entries of ``field`` as a slice."""
        o = self.offset(field)
        return slice(o, o + self._sizes[field])

    def pack(self, values: Mapping[str, object], rows: int | None = None) -> np.ndarray:
        """An array holding exactly ``values``, one entry per field entry.

        Parameters
        ----------
        values : mapping of field name to scalar or array
            Every field, and nothing else. A field of size n takes n values (a matrix is
            flattened row-major); with ``rows``, a leading axis of ``rows`` (or a scalar /
            an n-vector broadcast to every row).
        rows : int, optional
            Pack ``rows`` arrays at once: shape ``(rows, size)`` instead of ``(size,)``.
        """
        missing = [f for f in self._offsets if f not in values]
        extra = [f for f in values if f not in self._offsets]
        if missing:
            raise ValueError(f"layout {self.name!r}: packer leaves field(s) {missing} unset")
        if extra:
            raise ValueError(f"layout {self.name!r}: packer sets unknown field(s) {extra}")
        lead = () if rows is None else (rows,)
        out = np.empty((*lead, self.size), dtype=self.dtype)
        for field, value in values.items():
            n = self._sizes[field]
            v = np.asarray(value, dtype=self.dtype)
            try:
                v = np.broadcast_to(_entries(v, n), (*lead, n))
            except ValueError:
                raise ValueError(
                    f"layout {self.name!r}: field {field!r} takes {n} entries per row, got "
                    f"shape {np.shape(value)}"
                ) from None
            out[..., self.slice(field)] = v
        return out

    def unpack(self, array: np.ndarray) -> dict[str, np.ndarray]:
        """The fields of a packed array (views), by name; a size-1 field without its axis,
        so that ``pack(unpack(a))`` is ``a``."""
        a = np.asarray(array)
        if a.shape[-1] != self.size:
            raise ValueError(f"layout {self.name!r}: last axis has {a.shape[-1]} != {self.size}")
        return {
            f: a[..., o] if self._sizes[f] == 1 else a[..., self.slice(f)]
            for f, o in self._offsets.items()
        }

    def __repr__(self) -> str:
        inner = ", ".join(f"({f!r}, {n})" for f, n in self.fields)
        return f"Layout({self.name!r}, [{inner}])"


def _entries(v: np.ndarray, n: int) -> np.ndarray:
    """``v`` with its trailing axes holding one field's ``n`` entries merged into one
    (a scalar field gains an axis; a 3×3 matrix is flattened row-major)."""
    if n == 1:
        return v[..., None]
    if v.ndim >= 2 and v.shape[-1] != n and v.shape[-2] * v.shape[-1] == n:
        return v.reshape(*v.shape[:-2], n)
    return v
