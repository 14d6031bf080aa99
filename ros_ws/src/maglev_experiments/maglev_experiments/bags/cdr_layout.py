"""Fixed CDR layouts: decode (and encode) many serialized messages of one type at once.

A message whose strings and sequences have the same lengths in every sample has every field at
the same byte offset. :func:`compile_layout` reads the type's fields from its definitions (rosbags
``Typesdict``) and has the layout engine (:mod:`maglev_plant.cdr`, which the hot-topic codec uses
too) read one sample's lengths and place the fields; :meth:`CdrLayout.decode` then reads a whole
``(n, size)`` byte matrix through one numpy structured view. :meth:`CdrLayout.matches` checks
the length prefixes (and the size) so a row with a different layout is never misread.

Trailing bytes after the last field (end padding, or the slack of rclpy's ``serialize_message``,
whose buffer is sized by an over-estimate) are accepted and ignored.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype

from maglev_plant.cdr import ENCAPSULATION_BYTES, Field, Slot, byte_order, place, signature_of
from maglev_plant.errors import WireFormatError

from .errors import LayoutError

#: rosbags primitive name -> (struct code, size); numpy type of a struct code.
_PRIMITIVES: dict[str, tuple[str, int]] = {
    "bool": ("?", 1), "byte": ("B", 1), "char": ("B", 1), "int8": ("b", 1), "uint8": ("B", 1),
    "int16": ("h", 2), "uint16": ("H", 2), "int32": ("i", 4), "uint32": ("I", 4),
    "int64": ("q", 8), "uint64": ("Q", 8), "float32": ("f", 4), "float64": ("d", 8),
}  # fmt: skip
_NUMPY = {"?": "?", "B": "u1", "b": "i1", "h": "i2", "H": "u2", "i": "i4", "I": "u4", "q": "i8", "Q": "u8",
          "f": "f4", "d": "f8"}  # fmt: skip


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


def fields_of(msgtype: str, typedefs: Mapping[str, Any], path: str = "") -> tuple[Field, ...]:
    """The :class:`~maglev_plant.cdr.Field` tuple of ``msgtype`` from rosbags field definitions
    (nested messages flattened; a sequence or array of messages keeps its element's fields)."""
    if msgtype not in typedefs:
        raise LayoutError(f"{path or msgtype}: no definition for {msgtype}")
    out: list[Field] = []
    for fname, (kind, arg) in typedefs[msgtype][1]:
        name = path + fname
        if kind == Nodetype.NAME:
            out += fields_of(arg, typedefs, name + ".")
        elif kind == Nodetype.BASE:
            out.append(_base(name, arg[0], None, scalar=True))
        else:
            (elem_kind, elem_arg), length = arg
            fixed = int(length) if kind == Nodetype.ARRAY else None
            if elem_kind == Nodetype.BASE:
                out.append(_base(name, elem_arg[0], fixed, scalar=False))
            elif elem_kind == Nodetype.NAME:
                out.append(Field(name, "msgseq", elem_arg, fixed=fixed, element=fields_of(elem_arg, typedefs)))
            else:
                raise LayoutError(f"{name}: nested arrays are not supported")
    return tuple(out)


def _base(name: str, typ: str, fixed: int | None, *, scalar: bool) -> Field:
    if typ in _PRIMITIVES:
        code, size = _PRIMITIVES[typ]
        return Field(name, "prim" if scalar else "seq", typ, code, size, fixed)
    if typ == "string":
        return Field(name, "string" if scalar else "strseq", typ, fixed=fixed)
    raise LayoutError(f"{name}: type {typ!r} has no fixed layout")


def _columns(fields: tuple[Field, ...], slots: tuple[Slot, ...], prefix: str, endian: str) -> list[Column]:
    """The numeric columns of placed ``fields`` (strings are not decoded)."""
    out: list[Column] = []
    for f, slot in zip(fields, slots, strict=True):
        if f.kind in ("prim", "seq"):
            code = _NUMPY[f.code]
            dtype = code if f.size == 1 else endian + code
            assert slot.offset is not None  # primitives always have a place
            out.append(Column(prefix + f.path, slot.offset, dtype, () if f.kind == "prim" else (slot.count,)))
        elif f.kind == "msgseq":
            for i, item in enumerate(slot.items):
                out += _columns(f.element, item, f"{prefix}{f.path}[{i}].", endian)
    return out


def _prefixes(fields: tuple[Field, ...], slots: tuple[Slot, ...]) -> list[int]:
    """Offsets of every length prefix of placed ``fields``, in field order."""
    out: list[int] = []
    for f, slot in zip(fields, slots, strict=True):
        if slot.prefix is not None:
            out.append(slot.prefix)
        if f.kind == "strseq":
            out += [s.prefix for s in slot.items]
        elif f.kind == "msgseq":
            for item in slot.items:
                out += _prefixes(f.element, item)
    return out


def compile_layout(sample: bytes | memoryview, msgtype: str, typedefs: Mapping[str, Any]) -> CdrLayout:
    """Layout of the messages of ``msgtype`` that have the same lengths as ``sample``.

    The fields are placed by the layout engine the hot-topic codec uses (:mod:`maglev_plant.cdr`).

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
    fields = fields_of(msgtype, typedefs)
    try:
        endian = byte_order(sample, msgtype)
        slots, end = place(fields, signature_of(fields, sample, msgtype))
    except WireFormatError as exc:
        raise LayoutError(f"sample: {exc}") from None
    prefixes = _prefixes(fields, slots)
    # End slack: up to 3 bytes of padding to 4, plus 4 per sequence, because rmw_fastrtps'
    # serialize_message sizes its buffer by an estimate that aligns even empty 8-byte sequences.
    slack = 3 + 4 * len(prefixes)  # every length prefix (strings too): generous, harmless
    if not end <= len(sample) <= end + slack:
        raise LayoutError(f"sample: {len(sample)} bytes do not fit {msgtype} (layout needs {end})")
    checks = [(0, sample[:ENCAPSULATION_BYTES]), *((o, sample[o : o + 4]) for o in prefixes)]
    return CdrLayout(msgtype, len(sample), tuple(_columns(fields, slots, "", endian)), tuple(checks), sample)
