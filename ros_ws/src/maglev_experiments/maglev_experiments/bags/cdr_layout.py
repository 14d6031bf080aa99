"""Fixed CDR layouts: decode (and encode) many serialized messages of one type at once.

A message whose strings and sequences have the same lengths in every sample has every field at
the same byte offset. :func:`compile_layout` walks one sample with the type's field definitions
(rosbags ``Typesdict``) to find those offsets; :meth:`CdrLayout.decode` then reads a whole
``(n, size)`` byte matrix through one numpy structured view. :meth:`CdrLayout.matches` checks
the length prefixes (and the size) so a row with a different layout is never misread.

Alignment follows XCDR1 as rosbags and Fast-CDR write it: relative to the byte after the 4-byte
encapsulation header, primitives aligned to their size, lengths to 4, no alignment for an empty
sequence. Trailing bytes after the last field (end padding, or the slack of rclpy's
``serialize_message``, whose buffer is sized by an over-estimate) are accepted and ignored.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype

from .errors import LayoutError

ENCAPSULATION_BYTES = 4
_PRIMITIVES: dict[str, tuple[str, int]] = {
    "bool": ("?", 1),
    "byte": ("u1", 1),
    "char": ("u1", 1),
    "int8": ("i1", 1),
    "uint8": ("u1", 1),
    "int16": ("i2", 2),
    "uint16": ("u2", 2),
    "int32": ("i4", 4),
    "uint32": ("u4", 4),
    "int64": ("i8", 8),
    "uint64": ("u8", 8),
    "float32": ("f4", 4),
    "float64": ("f8", 8),
}


@dataclass(frozen=True)
class Column:
    """A numeric field: dotted ``name``, byte ``offset``, numpy ``dtype``, per-message ``shape``."""

    name: str
    offset: int
    dtype: str
    shape: tuple[int, ...]


@dataclass(frozen=True)
class CdrLayout:
    """Byte layout shared by the serialized messages that :meth:`matches` accepts.

    Attributes
    ----------
    msgtype : str
        Message type.
    size : int
        Buffer length in bytes (including the encapsulation header and any end padding).
    columns : tuple of Column
        Numeric fields (strings are not decoded).
    checks : tuple of (int, bytes)
        Byte ranges (length prefixes, the encapsulation header) that must equal the sample's.
    template : bytes
        The sample the layout was compiled from (used by :meth:`encode`).
    """

    msgtype: str
    size: int
    columns: tuple[Column, ...]
    checks: tuple[tuple[int, bytes], ...]
    template: bytes

    def _struct(self) -> np.dtype:
        return np.dtype(
            {
                "names": [c.name for c in self.columns],
                "formats": [(c.dtype, c.shape) if c.shape else c.dtype for c in self.columns],
                "offsets": [c.offset for c in self.columns],
                "itemsize": self.size,
            }
        )

    def matches(self, rows: np.ndarray) -> np.ndarray:
        """Boolean mask ``(n,)``: rows of ``rows`` (uint8, shape ``(n, size)``) that have this layout."""
        rows = np.asarray(rows)
        if rows.ndim != 2 or rows.shape[1] != self.size:
            return np.zeros(rows.shape[0] if rows.ndim else 0, dtype=bool)
        ok = np.ones(rows.shape[0], dtype=bool)
        if self.checks:
            idx = np.concatenate([np.arange(o, o + len(b)) for o, b in self.checks])
            want = np.frombuffer(b"".join(b for _, b in self.checks), dtype=np.uint8)
            ok &= (rows[:, idx] == want).all(axis=1)
        return ok

    def decode(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """Field arrays from ``rows`` (uint8 ``(n, size)``): ``name -> (n, *shape)`` (native byte order)."""
        rows = np.ascontiguousarray(rows, dtype=np.uint8)
        if rows.ndim != 2 or rows.shape[1] != self.size:
            raise LayoutError(f"rows: need shape (n, {self.size}) for {self.msgtype}, got {rows.shape}")
        view = rows.view(self._struct()).reshape(rows.shape[0])
        return {
            c.name: np.ascontiguousarray(view[c.name]).astype(np.dtype(c.dtype).newbyteorder("="))
            for c in self.columns
        }

    def encode(self, fields: Mapping[str, Any], n: int) -> np.ndarray:
        """``(n, size)`` uint8 buffers: the template with the given fields (broadcast to ``n``) written in."""
        out = np.empty((n, self.size), dtype=np.uint8)
        out[:] = np.frombuffer(self.template, dtype=np.uint8)
        view = out.view(self._struct()).reshape(n)
        known = {c.name for c in self.columns}
        for name, value in fields.items():
            if name not in known:
                raise LayoutError(f"{name}: not a numeric field of {self.msgtype} with this layout")
            view[name] = value
        return out


class _Walker:
    def __init__(self, sample: bytes, typedefs: Mapping[str, Any]) -> None:
        self.buf = sample
        self.defs = typedefs
        self.pos = 0  # relative to the end of the encapsulation header
        self.columns: list[Column] = []
        self.checks: list[tuple[int, bytes]] = [(0, sample[:ENCAPSULATION_BYTES])]
        self.endian = "<" if sample[1] == 1 else ">"

    def align(self, size: int) -> None:
        self.pos += -self.pos % size

    def u32(self) -> int:
        self.align(4)
        start = ENCAPSULATION_BYTES + self.pos
        if start + 4 > len(self.buf):
            raise LayoutError("sample is shorter than its type needs")
        self.checks.append((start, self.buf[start : start + 4]))
        self.pos += 4
        return int.from_bytes(self.buf[start : start + 4], "little" if self.endian == "<" else "big")

    def primitive(self, name: str, typ: str, shape: tuple[int, ...]) -> None:
        code, size = _PRIMITIVES[typ]
        count = int(np.prod(shape)) if shape else 1
        dtype = code if size == 1 else self.endian + code
        if count == 0:  # an empty sequence is not aligned; keep a (n, 0) column
            self.columns.append(Column(name, ENCAPSULATION_BYTES + self.pos, dtype, shape))
            return
        self.align(size)
        self.columns.append(Column(name, ENCAPSULATION_BYTES + self.pos, dtype, shape))
        self.pos += size * count

    def string(self) -> None:
        length = self.u32()  # includes the terminating NUL
        self.pos += length

    def element(self, name: str, desc: tuple[Any, Any], shape: tuple[int, ...] = ()) -> None:
        kind, arg = desc
        count = shape[0] if shape else 1
        if kind == Nodetype.BASE:
            typ = arg[0]
            if typ in _PRIMITIVES:
                self.primitive(name, typ, shape)
            elif typ == "string":
                for _ in range(count):
                    self.string()
            else:
                raise LayoutError(f"{name}: type {typ!r} has no fixed layout")
        elif kind == Nodetype.NAME:
            for i in range(count):
                self.message(arg, f"{name}[{i}]." if shape else f"{name}.")
        else:
            raise LayoutError(f"{name}: nested arrays are not supported")

    def message(self, msgtype: str, prefix: str) -> None:
        if msgtype not in self.defs:
            raise LayoutError(f"{prefix or msgtype}: no definition for {msgtype}")
        for fname, (kind, arg) in self.defs[msgtype][1]:
            name = prefix + fname
            if kind in (Nodetype.BASE, Nodetype.NAME):
                self.element(name, (kind, arg))
            else:
                elem, length = arg
                count = self.u32() if kind == Nodetype.SEQUENCE else int(length)
                self.element(name, elem, (count,))


def compile_layout(sample: bytes | memoryview, msgtype: str, typedefs: Mapping[str, Any]) -> CdrLayout:
    """Layout of the messages of ``msgtype`` that have the same lengths as ``sample``.

    Parameters
    ----------
    sample : bytes
        One serialized message (CDR with its 4-byte encapsulation header).
    msgtype : str
        Its type, e.g. ``maglev_interfaces/msg/GapMeasurement``.
    typedefs : Mapping
        rosbags field definitions (``Typestore.fielddefs`` or ``get_types_from_msg`` output)
        covering ``msgtype`` and every type it uses.

    Raises
    ------
    LayoutError
        Unsupported encapsulation or field type, or ``sample`` does not fit the type.
    """
    sample = bytes(sample)
    if len(sample) < ENCAPSULATION_BYTES or sample[0] != 0 or sample[1] not in (0, 1):
        raise LayoutError(f"sample: not a plain CDR buffer of {msgtype} (encapsulation {sample[:2].hex()})")
    walker = _Walker(sample, typedefs)
    walker.message(msgtype, "")
    end = ENCAPSULATION_BYTES + walker.pos
    # End slack: up to 3 bytes of padding to 4, plus 4 per sequence, because rmw_fastrtps'
    # serialize_message sizes its buffer by an estimate that aligns even empty 8-byte sequences.
    slack = 3 + 4 * (len(walker.checks) - 1)  # every length prefix (strings too): generous, harmless
    if not end <= len(sample) <= end + slack:
        raise LayoutError(f"sample: {len(sample)} bytes do not fit {msgtype} (layout needs {end})")
    return CdrLayout(msgtype, len(sample), tuple(walker.columns), tuple(walker.checks), sample)
