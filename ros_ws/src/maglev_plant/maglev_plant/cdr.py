"""The CDR layout engine: where every field of a message sits, for the lengths one buffer has.

One description of the wire format serves both codecs of the toolkit: the hot-topic codec
(:mod:`maglev_plant.wire`, one ``struct`` per layout, single messages) and the bulk bag reader
(:mod:`maglev_experiments.bags.cdr_layout`, one numpy view per layout, whole topics).

Wire format: XCDR1 as Fast-CDR and rosbags write it. A 4-byte encapsulation header (``00 01``:
little endian, ``00 00``: big endian), then the fields in order, each primitive aligned to its size
(8 for 64-bit types) relative to the byte after the header; strings and sequences are a ``uint32``
length (strings count their terminating NUL) then the elements; an empty sequence is not aligned;
a fixed-size array has no length. Constants are not serialized.

A message type is a tuple of :class:`Field` (nested messages flattened in field order, dotted
paths; a sequence of messages keeps its element's fields). Its *signature* in one buffer is the
tuple of the variable lengths in field order: per string its byte count without the NUL (-1 for
a zero length prefix), per sequence of primitives its length, per sequence (or array) of strings
the tuple of their counts, per sequence (or array) of messages the tuple of the elements'
signatures. :func:`signature_of` reads it from a buffer, checking every bound (the error names the
field); :func:`place` gives every field's :class:`Slot` and the size of the buffer for a signature.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from maglev_plant.errors import WireFormatError

ENCAPSULATION_BYTES = 4
KINDS = ("prim", "string", "seq", "strseq", "msgseq")
Signature = tuple[Any, ...]


@dataclass(frozen=True)
class Field:
    """A field that is not a message.

    ``kind``: ``"prim"`` (one primitive), ``"string"``, ``"seq"`` (primitives), ``"strseq"``
    (strings), ``"msgseq"`` (messages, whose fields are ``element``). ``code`` and ``size`` are the
    primitive's ``struct`` code and byte size (prim, seq). ``fixed`` is the length of a fixed-size
    array (no length prefix); ``None`` for a sequence.
    """

    path: str
    kind: str
    typ: str
    code: str = ""
    size: int = 0
    fixed: int | None = None
    element: tuple[Field, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"{self.path}: kind must be one of {KINDS}, not {self.kind!r}")


@dataclass(frozen=True)
class Slot:
    """Where one field sits in one layout (byte offsets from the start of the buffer).

    ``offset``: the first element (prim, seq), the content (string; ``None`` for a zero length
    prefix); ``count``: elements (seq), bytes without the NUL (string); ``prefix``: the length
    prefix (``None`` for a primitive or a fixed-size array); ``items``: one slot per string
    (strseq) or one tuple of slots per message (msgseq).
    """

    offset: int | None
    count: int = 1
    prefix: int | None = None
    items: tuple[Any, ...] = ()


def byte_order(data: bytes | bytearray | memoryview, msgtype: str) -> str:
    """``"<"`` or ``">"`` from the encapsulation header of ``data``; WireFormatError if it is not plain CDR."""
    if len(data) < ENCAPSULATION_BYTES or data[0] != 0 or data[1] not in (0, 1):
        head = bytes(data[:ENCAPSULATION_BYTES]).hex(" ")
        raise WireFormatError(msgtype, None, f"not a plain CDR buffer (encapsulation header {head!r})")
    return "<" if data[1] == 1 else ">"


def signature_of(fields: Sequence[Field], data: bytes | bytearray | memoryview, msgtype: str) -> Signature:
    """The signature of ``data`` (slow: checks every bound and that strings are UTF-8; a
    WireFormatError names the field). Bytes after the last field are not looked at."""
    walker = _Walker(data, msgtype, struct.Struct(byte_order(data, msgtype) + "I").unpack_from)
    return walker.message(fields)


class _Walker:
    def __init__(self, data: bytes | bytearray | memoryview, msgtype: str, u32: Any) -> None:
        self.data, self.msgtype, self.u32 = data, msgtype, u32
        self.total = len(data)
        self.pos = ENCAPSULATION_BYTES

    def need(self, f: Field, end: int, what: str) -> None:
        if end > self.total:
            why = f"buffer too short: {what} needs {end} bytes, has {self.total}"
            raise WireFormatError(self.msgtype, f.path, why)

    def prefix(self, f: Field) -> int:
        self.pos += -(self.pos - ENCAPSULATION_BYTES) % 4
        self.need(f, self.pos + 4, "length prefix")
        self.pos += 4
        return int(self.u32(self.data, self.pos - 4)[0])

    def string(self, f: Field) -> int:
        n = self.prefix(f)
        self.need(f, self.pos + n, f"string of {n} bytes")
        try:
            str(self.data[self.pos : self.pos + n - 1] if n else b"", "utf-8")
        except UnicodeDecodeError as exc:
            raise WireFormatError(self.msgtype, f.path, f"string is not UTF-8: {exc}") from None
        self.pos += n
        return n - 1

    def message(self, fields: Sequence[Field]) -> Signature:
        key: list[Any] = []
        for f in fields:
            if f.kind == "prim":
                self.pos += -(self.pos - ENCAPSULATION_BYTES) % f.size
                self.need(f, self.pos + f.size, f.typ)
                self.pos += f.size
                continue
            if f.kind == "string":
                key.append(self.string(f))
                continue
            n = f.fixed if f.fixed is not None else self.prefix(f)
            if f.kind == "seq":
                if n:
                    self.pos += -(self.pos - ENCAPSULATION_BYTES) % f.size
                    self.need(f, self.pos + n * f.size, f"sequence of {n} elements")
                    self.pos += n * f.size
                if f.fixed is None:
                    key.append(n)
            elif f.kind == "strseq":
                self.need(f, self.pos + 4 * n, f"sequence of {n} strings")
                key.append(tuple(self.string(f) for _ in range(n)))
            else:
                key.append(tuple(self.message(f.element) for _ in range(n)))
        return tuple(key)


def place(fields: Sequence[Field], signature: Signature) -> tuple[tuple[Slot, ...], int]:
    """The slot of every field of ``fields`` in the layout of ``signature``, and the buffer size
    (header included, no end padding)."""
    placer = _Placer()
    slots = placer.message(fields, iter(signature))
    return slots, placer.pos


class _Placer:
    def __init__(self) -> None:
        self.pos = ENCAPSULATION_BYTES

    def align(self, size: int) -> int:
        self.pos += -(self.pos - ENCAPSULATION_BYTES) % size
        return self.pos

    def prefix(self) -> int:
        at = self.align(4)
        self.pos += 4
        return at

    def string(self, n: int) -> Slot:
        at = self.prefix()
        if n < 0:
            return Slot(None, 0, at)
        content = self.pos
        self.pos += n + 1
        return Slot(content, n, at)

    def message(self, fields: Sequence[Field], lengths: Any) -> tuple[Slot, ...]:
        slots: list[Slot] = []
        for f in fields:
            if f.kind == "prim":
                at = self.align(f.size)
                self.pos += f.size
                slots.append(Slot(at))
            elif f.kind == "string":
                slots.append(self.string(next(lengths)))
            elif f.kind == "seq":
                n: int = next(lengths) if f.fixed is None else f.fixed
                prefix = self.prefix() if f.fixed is None else None
                at = self.align(f.size) if n else self.pos  # an empty sequence is not aligned
                self.pos += n * f.size
                slots.append(Slot(at, n, prefix))
            else:
                signatures: tuple[Any, ...] = next(lengths)  # per string its count, per message its signature
                prefix = self.prefix() if f.fixed is None else None
                if f.kind == "strseq":
                    items: tuple[Any, ...] = tuple(self.string(n) for n in signatures)
                else:
                    items = tuple(self.message(f.element, iter(sig)) for sig in signatures)
                slots.append(Slot(None, len(signatures), prefix, items))
        return tuple(slots)
