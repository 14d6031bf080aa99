"""Fast CDR codec for the hot topics: pre-serialized bytes instead of rosidl message objects.

``WireCodec(MsgClass)`` reads the rosidl-generated class's field description
(``get_fields_and_field_types()``, nested types through their own classes) once and generates
Python source for that type: ``encode_values`` / ``encode`` pack a whole message with one
``struct.Struct.pack`` and ``decode`` unpacks it with one ``unpack_from``. A message's byte layout
is fixed once its string and sequence lengths are known, so a layout (one ``Struct``) is cached per
*length signature*: the tuple of those lengths in field order (a sequence of strings contributes
the tuple of its strings' lengths). ``decode`` tries the layout it saw last and checks every length
prefix against it; on a mismatch it tries the layout before that, then walks the buffer field by
field (with bounds checks that name the field) and switches to the matching layout.

Wire format: XCDR1 little endian as Fast-CDR writes it (rmw_fastrtps): the encapsulation header
``00 01 00 00``, then the fields in order, each primitive aligned to its size (8 for 64-bit types)
relative to the byte after the header; strings and sequences are a ``uint32`` length (strings count
their terminating NUL) then the elements, and an empty sequence is not aligned. Constants are not
serialized. Trailing bytes after the last field (rmw_fastrtps' ``serialize_message`` sizes its
buffer by an over-estimate) are ignored.

Values: a message is a tuple of its field values in field order; a nested message is a tuple the
same way (a decoded record is one); a ``builtin_interfaces/Time`` or ``Duration`` may also be an
integer of nanoseconds. Sequences are any sized iterables (list, tuple, ``array.array``, numpy 1-d
array); ``decode`` returns them as tuples. Supported field types: bool, byte, (u)int8..64,
float32/64, string, nested messages, and unbounded sequences of primitives or strings.

This module needs only the generated message classes, not rclpy.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from maglev_plant.cdr import ENCAPSULATION_BYTES, Field, Slot, place, signature_of
from maglev_plant.errors import UnsupportedFieldError, WireFormatError
from maglev_plant.wire_types import (
    _CDR_LE,
    _ENCODE_ERRORS,
    _MAX_LAYOUTS,
    ENCAPSULATION,
    _compile_tree,
    _defaults,
    _no_record,
    _Node,
    _Source,
    _split_ns,
    fields_of,
    msgtype_of,
    record_class,
)

__all__ = [
    "ENCAPSULATION", "UnsupportedFieldError", "WireCodec", "WireFormatError", "fields_of", "msgtype_of", "record_class",
]


class WireCodec:
    """Encoder/decoder of one message type's CDR bytes, generated from its rosidl class.

    Parameters
    ----------
    msg_class : type
        A rosidl-generated message class, e.g. ``maglev_interfaces.msg.GapMeasurement``.

    Attributes
    ----------
    msgtype : str
        ``pkg/msg/Name``.
    record : type
        The namedtuple class :meth:`decode` returns; nested messages have their own record classes.
    defaults : record
        The values of a default-constructed message (what :meth:`encode` uses for missing fields).

    Raises
    ------
    UnsupportedFieldError
        The type (or a nested type) has a field type this codec does not handle.

    Examples
    --------
    >>> gap = WireCodec(GapMeasurement)
    >>> data = gap.encode(1_500_000, sample_index=3, gap_m=[5e-3], in_range=[True])
    >>> gap.decode(data).header.stamp
    Time(sec=0, nanosec=1500000)

    Methods (generated per codec in ``__init__`` and set as instance attributes: no wrapper call)
    -------
    encode(stamp=None, /, **fields) -> bytes
        CDR bytes (with the encapsulation header) of a message given by field name. ``stamp``
        (int ns or ``(sec, nanosec)``, positional only) exists only for types with a
        ``header: std_msgs/Header`` field: it sets ``header.stamp`` with ``frame_id = ''`` (give
        ``header=`` instead for another frame; both is a TypeError). A missing field takes its
        default. Raises WireFormatError when a value does not fit its field (wrong type, out of
        range, not UTF-8 encodable).
    encode_values(values: tuple) -> bytes
        CDR bytes of a message given as the tuple of its field values in field order;
        ``codec.encode_values(codec.decode(data))`` gives back ``data`` without its trailing slack
        (padding bytes aside, which are written as zeros).
    decode(data: bytes | bytearray | memoryview) -> record
        The record (namedtuple, nested records for nested messages) of a CDR buffer; sequences come
        back as tuples, ``Time`` as a ``(sec, nanosec)`` record; bytes after the last field are
        ignored. Raises WireFormatError when the buffer is not little-endian CDR, ends before a
        field or inside a string or sequence (the message names the field), or a string is not UTF-8.
    """

    encode: Callable[..., bytes]
    encode_values: Callable[[tuple], bytes]
    decode: Callable[[bytes | bytearray | memoryview], Any]

    def __init__(self, msg_class: type) -> None:
        self.msg_class = msg_class
        self.msgtype = msgtype_of(msg_class)
        self._leaves: list[Field] = []
        self._tree = _compile_tree(msg_class, "", self._leaves)
        self.record = self._tree.record
        self.defaults = _defaults(self._tree, msg_class())
        self._pack_cache: dict[tuple, Callable[..., bytes]] = {}
        self._decode_cache: dict[tuple, Callable[..., Any]] = {}
        self._previous: Callable[..., Any] | None = None  # the layout decoded before the current one
        self.encode_values, self.encode = self._generate_encoders()
        trampoline = _Source()
        trampoline.lines += ["def decode(data):", "    return _cur(data)"]
        self._slow = self._slow_decode  # one bound method, so ``is`` can tell it from a decoder
        (self.decode,) = trampoline.compile(["decode"], {"_cur": self._slow})
        if all(leaf.kind == "prim" for leaf in self._leaves):
            self._switch(())

    # -- encoding ---------------------------------------------------------------------------------

    def _generate_encoders(self) -> list[Callable]:
        src, tree, leaves = _Source(), self._tree, self._leaves
        body: list[str] = []

        def unpack(node: _Node, var: str) -> None:
            if node.stamp:
                body.append(f"if not _isinstance({var}, _tuple): {var} = _split_ns({var})")
            names = []
            for k, child in enumerate(node.children):
                names.append(f"{var}_{k}" if isinstance(child, _Node) else f"_a{child}")
            body.append(f"({', '.join(names)},) = {var}")
            for name, child in zip(names, node.children, strict=True):
                if isinstance(child, _Node):
                    unpack(child, name)

        unpack(tree, "_values")
        key, args = [], ["_CDR_LE"]
        for i, leaf in enumerate(leaves):
            if leaf.kind == "prim":
                args.append(f"_a{i}")
            elif leaf.kind == "seq":
                key.append(f"_len(_a{i})")
                args += [f"_len(_a{i})", f"*_a{i}"]
            elif leaf.kind == "string":
                body.append(f"_b{i} = _a{i}.encode()")
                key.append(f"_len(_b{i})")
                args += [f"_len(_b{i}) + 1", f"_b{i}"]
            else:
                body.append(f"_b{i} = [_s.encode() for _s in _a{i}]")
                key.append(f"_tuple(_map(_len, _b{i}))")
                args += [f"_len(_b{i})", f"*[_y for _s in _b{i} for _y in (_len(_s) + 1, _s)]"]
        if key:
            body += [f"_key = ({', '.join(key)},)", "_pack = _cache.get(_key)",
                     "if _pack is None: _pack = _make(_key)"]  # fmt: skip
        else:
            body.append(f"_pack = {src.ref(struct.Struct(self._layout(())[0]).pack)}")
        body.append(f"return _pack({', '.join(args)})")
        errors = src.ref(_ENCODE_ERRORS)
        guarded = ["    try:", *(f"        {line}" for line in body), f"    except {errors}:",
                   "        raise _diagnose(_values) from None"]  # fmt: skip
        src.lines += ["def encode_values(_values):", *guarded]
        defaults = [src.ref(v, "_d") for v in self.defaults]
        fields = self.record._fields
        params = ", ".join(f"{name}={d}" for name, d in zip(fields, defaults, strict=True))
        has_header = dict(fields_of(self.msg_class)).get("header") == "std_msgs/Header"
        src.lines.append(f"def encode({'_stamp=None, /, ' if has_header else ''}*, {params}):")
        if has_header:
            d_header = defaults[fields.index("header")]
            src.lines += ["    if _stamp is not None:",
                          f"        if header is not {d_header}:",
                          "            raise TypeError('encode: give the stamp or header=, not both')",
                          "        header = (_stamp, '')"]  # fmt: skip
        src.lines.append(f"    _values = ({', '.join(fields)},)")
        src.lines += guarded
        env = {"_CDR_LE": _CDR_LE, "_cache": self._pack_cache, "_make": self._make_pack,
               "_split_ns": _split_ns, "_diagnose": self._diagnose,
               "_len": len, "_tuple": tuple, "_map": map, "_isinstance": isinstance}  # fmt: skip
        return src.compile(["encode_values", "encode"], env)

    def _make_pack(self, key: tuple) -> Callable[..., bytes]:
        if len(self._pack_cache) >= _MAX_LAYOUTS:
            self._pack_cache.clear()
        pack = self._pack_cache[key] = struct.Struct(self._layout(key)[0]).pack
        return pack

    def _diagnose(self, values: Any) -> WireFormatError:
        """The error naming the first field whose value does not fit (called after a failed pack)."""

        def fail(path: str, value: Any, why: str) -> WireFormatError:
            return WireFormatError(self.msgtype, path or None, f"{why} (got {value!r:.80})")

        def check(node: _Node, value: Any, path: str) -> WireFormatError | None:
            if node.stamp and not isinstance(value, tuple):
                try:
                    value = _split_ns(value)
                except TypeError:
                    return fail(path, value, "need nanoseconds (int) or (sec, nanosec)")
            try:
                items = tuple(value)
            except TypeError:
                return fail(path, value, f"need a tuple of {len(node.children)} field values")
            if len(items) != len(node.children):
                return fail(path, value, f"need {len(node.children)} field values, got {len(items)}")
            for item, child, name in zip(items, node.children, node.record._fields, strict=True):
                sub = f"{path}.{name}" if path else name
                bad = check(child, item, sub) if isinstance(child, _Node) else leaf(self._leaves[child], item)
                if bad is not None:
                    return bad
            return None

        def leaf(spec: Field, value: Any) -> WireFormatError | None:
            try:
                if spec.kind == "prim":
                    struct.pack("<" + spec.code, value)
                elif spec.kind == "seq":
                    struct.pack(f"<{len(value)}{spec.code}", *value)
                elif spec.kind == "string":
                    value.encode()
                else:
                    [s.encode() for s in value]
            except _ENCODE_ERRORS as exc:
                return fail(spec.path, value, f"does not fit {spec.typ}: {exc}")
            return None

        found = check(self._tree, values, "")
        return found or WireFormatError(self.msgtype, None, f"cannot encode {values!r:.80}")

    # -- layouts ----------------------------------------------------------------------------------

    def _layout(self, key: tuple) -> tuple[str, list[Any], int]:
        """Struct format, per-leaf tuple indices, and size in bytes of the layout of ``key``.

        ``key`` is the :mod:`~maglev_plant.cdr` signature (per string its byte count without the
        NUL, -1 for a zero length prefix; per sequence its length; per sequence of strings the
        tuple of their counts); the engine places the fields, this turns the places into one
        ``struct`` format. Per leaf: prim -> index; string -> (prefix index, content index (None
        for -1), byte count); seq -> (prefix index, start, stop); strseq -> (prefix index, [string entries]).
        """
        slots, size = place(self._leaves, key)
        where: list[Any] = []  # per leaf: an int or a tuple, by kind (see above)
        fmt = ["<H2x"]  # the header: '<H' reads the encapsulation kind
        pos, idx = ENCAPSULATION_BYTES, 1  # pos: bytes covered by fmt; idx into the unpacked tuple

        def put(offset: int | None, code: str, size: int, items: int) -> int:
            nonlocal pos, idx
            assert offset is not None  # the codec's field kinds have every prefix and element placed
            pad = offset - pos
            fmt.append(f"{pad}x{code}" if pad else code)
            pos, idx = offset + size, idx + items
            return idx - items

        def string(slot: Slot) -> tuple[int, int | None, int]:
            prefix = put(slot.prefix, "I", 4, 1)
            if slot.offset is None:
                return prefix, None, -1
            return prefix, put(slot.offset, f"{slot.count}sx", slot.count + 1, 1), slot.count

        for leaf, slot in zip(self._leaves, slots, strict=True):
            if leaf.kind == "prim":
                where.append(put(slot.offset, leaf.code, leaf.size, 1))
            elif leaf.kind == "string":
                where.append(string(slot))
            elif leaf.kind == "seq":
                n, prefix = slot.count, put(slot.prefix, "I", 4, 1)
                start = put(slot.offset, f"{n}{leaf.code}", n * leaf.size, n) if n else idx
                where.append((prefix, start, start + n))
            else:
                where.append((put(slot.prefix, "I", 4, 1), [string(s) for s in slot.items]))
        return "".join(fmt), where, size

    # -- decoding ---------------------------------------------------------------------------------

    def _switch(self, key: tuple) -> Callable[..., Any]:
        """Make the layout of ``key`` the one ``decode`` tries first; returns its decoder."""
        fast = self._decode_cache.get(key)
        if fast is None:
            fast = self._generate_decoder(key)
            if len(self._decode_cache) >= _MAX_LAYOUTS:
                self._decode_cache.clear()
            self._decode_cache[key] = fast
        self.decode.__globals__["_cur"] = fast
        return fast

    def _generate_decoder(self, key: tuple) -> Callable[..., Any]:
        fmt, where, size = self._layout(key)
        src = _Source()
        checks = ["_t[0] == _CDR_LE"]

        def string(entry: tuple[int, int | None, int]) -> str:
            prefix, content, n = entry
            checks.append(f"_t[{prefix}] == {n + 1}")
            return "''" if content is None or n == 0 else f"_t[{content}].decode()"

        def expr(node: _Node) -> str:
            parts = []
            for child in node.children:
                if isinstance(child, _Node):
                    parts.append(expr(child))
                    continue
                kind, entry = self._leaves[child].kind, where[child]
                if kind == "prim":
                    parts.append(f"_t[{entry}]")
                elif kind == "string":
                    parts.append(string(entry))
                elif kind == "seq":
                    checks.append(f"_t[{entry[0]}] == {entry[2] - entry[1]}")
                    parts.append(f"_t[{entry[1]}:{entry[2]}]" if entry[2] > entry[1] else "()")
                else:
                    checks.append(f"_t[{entry[0]}] == {len(entry[1])}")
                    parts.append(f"({''.join(string(e) + ', ' for e in entry[1])})")
            return f"_tn({src.ref(node.record, '_r')}, ({', '.join(parts)},))"

        build = expr(self._tree)
        src.lines += [f"def fast(data, _miss=_slow, _unpack={src.ref(struct.Struct(fmt).unpack_from)}):",
                      f"    if _len(data) >= {size}:",
                      "        _t = _unpack(data)",
                      f"        if {' and '.join(checks)}:",
                      "            try:",
                      f"                return {build}",
                      "            except UnicodeDecodeError:",
                      "                pass",
                      "    return _miss(data)"]  # fmt: skip
        return src.compile(["fast"], {"_slow": self._slow, "_CDR_LE": _CDR_LE, "_len": len})[0]

    def _slow_decode(self, data: bytes | bytearray | memoryview) -> Any:
        current = self.decode.__globals__["_cur"]
        if self._previous is not None:  # two alternating layouts: no walk
            record = self._previous(data, _no_record)
            if record is not None:
                self.decode.__globals__["_cur"], self._previous = self._previous, current
                return record
        fast = self._switch(self._walk(data))
        self._previous = current if current is not self._slow else None
        return fast(data, self._inconsistent)

    def _inconsistent(self, data: bytes | bytearray | memoryview) -> Any:
        raise AssertionError(f"{self.msgtype}: generated decoder disagrees with the checked walk")

    def _walk(self, data: bytes | bytearray | memoryview) -> tuple:
        """Length signature of ``data``, checking every bound and string (slow, names the field)."""
        if len(data) < 4 or data[:2] != ENCAPSULATION[:2]:
            head = bytes(data[:4]).hex(" ")
            raise WireFormatError(self.msgtype, None, f"not little-endian CDR (encapsulation header {head!r})")
        return signature_of(self._leaves, data, self.msgtype)
