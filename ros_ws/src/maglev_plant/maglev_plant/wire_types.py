"""The message-type side of the CDR codec: a rosidl class's fields as a tree of leaves.

:func:`_compile_tree` reads ``get_fields_and_field_types()`` of a rosidl-generated class (nested
types through their own classes) into ``_Node`` / ``_Leaf`` records with each field's struct code,
size and kind; :class:`_Source` holds the Python source the codec generates from that tree. Used
by :mod:`maglev_plant.wire`; the leaves are :class:`maglev_plant.cdr.Field`, placed by the layout
engine :mod:`maglev_plant.cdr`.
"""

from __future__ import annotations

import importlib
import keyword
import operator
import struct
from collections import namedtuple
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Protocol, cast

from maglev_plant.cdr import Field
from maglev_plant.errors import UnsupportedFieldError

ENCAPSULATION = b"\x00\x01\x00\x00"
_CDR_LE = int.from_bytes(ENCAPSULATION[:2], "little")  # what '<H' reads from a CDR_LE header
_NS_PER_S = 1_000_000_000
_MAX_LAYOUTS = 256  # per codec and direction; the cache is cleared when it grows past this
_PRIMITIVES: dict[str, tuple[str, int]] = {
    "boolean": ("?", 1), "octet": ("c", 1), "uint8": ("B", 1), "int8": ("b", 1),
    "uint16": ("H", 2), "int16": ("h", 2), "uint32": ("I", 4), "int32": ("i", 4),
    "uint64": ("Q", 8), "int64": ("q", 8), "float": ("f", 4), "double": ("d", 8),
}  # fmt: skip
_STAMP_TYPES = frozenset({"builtin_interfaces/msg/Time", "builtin_interfaces/msg/Duration"})
_ENCODE_ERRORS = (struct.error, TypeError, ValueError, AttributeError, OverflowError)


class _RosidlClass(Protocol):
    """What the codec reads of a rosidl-generated message class (the generated modules are untyped)."""

    def get_fields_and_field_types(self) -> dict[str, str]: ...


class RecordClass(Protocol):
    """A namedtuple class made by :func:`record_class` (typeshed types ``namedtuple()`` as a plain
    ``type[tuple]``, without ``_fields``)."""

    _fields: tuple[str, ...]

    def __call__(self, *values: Any) -> tuple[Any, ...]: ...


def fields_of(msg_class: type) -> dict[str, str]:
    """``msg_class.get_fields_and_field_types()``: field name -> rosidl type, in declaration order."""
    return cast(_RosidlClass, msg_class).get_fields_and_field_types()


@dataclass(frozen=True)
class _Node:
    """A message: its record class and children (a ``_Node`` or an index into the leaves)."""

    record: RecordClass
    children: tuple[_Node | int, ...]
    stamp: bool  # builtin_interfaces Time/Duration: an int of nanoseconds is accepted too


_RECORDS: dict[type, RecordClass] = {}


def record_class(msg_class: type) -> RecordClass:
    """The namedtuple that ``decode`` returns for ``msg_class`` (same name and field names)."""
    if msg_class not in _RECORDS:
        names = list(fields_of(msg_class))
        _RECORDS[msg_class] = cast(RecordClass, namedtuple(msg_class.__name__, names, module=__name__))
    return _RECORDS[msg_class]


def msgtype_of(msg_class: type) -> str:
    """``pkg/msg/Name`` of a rosidl-generated message class."""
    return f"{msg_class.__module__.split('.')[0]}/msg/{msg_class.__name__}"


def _resolve(type_name: str) -> type:
    pkg, *_, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _leaf_of(path: str, typ: str) -> Field | None:
    if typ in _PRIMITIVES:
        return Field(path, "prim", typ, *_PRIMITIVES[typ])
    if typ == "string":
        return Field(path, "string", typ)
    if typ.startswith("sequence<") and typ.endswith(">"):
        elem = typ[len("sequence<") : -1]
        if elem in _PRIMITIVES:
            return Field(path, "seq", typ, *_PRIMITIVES[elem])
        if elem == "string":
            return Field(path, "strseq", typ)
    return None


def _compile_tree(msg_class: type, prefix: str, leaves: list[Field]) -> _Node:
    fields = fields_of(msg_class)
    if not fields:
        raise UnsupportedFieldError(f"{msgtype_of(msg_class)}: messages without fields are not supported")
    children: list[_Node | int] = []
    for name, typ in fields.items():
        path = prefix + name
        if keyword.iskeyword(name):
            raise UnsupportedFieldError(f"{path}: a field named after a Python keyword is not supported")
        leaf = _leaf_of(path, typ)
        if leaf is not None:
            leaves.append(leaf)
            children.append(len(leaves) - 1)
        elif "/" in typ and "<" not in typ and "[" not in typ:
            children.append(_compile_tree(_resolve(typ), path + ".", leaves))
        else:
            raise UnsupportedFieldError(f"{path}: field type {typ!r} is not supported")
    return _Node(record_class(msg_class), tuple(children), msgtype_of(msg_class) in _STAMP_TYPES)


def _split_ns(value: Any) -> tuple[int, int]:
    """(sec, nanosec) of a stamp given as integer nanoseconds or as a (sec, nanosec) pair."""
    try:
        return divmod(operator.index(value), _NS_PER_S)
    except TypeError:
        return tuple(value)


def _defaults(node: _Node, msg: Any) -> tuple:
    out: list[Any] = []
    for name, child in zip(node.record._fields, node.children, strict=True):
        value = getattr(msg, name)
        if isinstance(child, _Node):
            out.append(_defaults(child, value))
        else:
            out.append(value if isinstance(value, (bool, int, float, str, bytes)) else tuple(value))
    return node.record(*out)


def _no_record(data: object) -> None:
    return None


class _Source:
    """Generated code: lines, and the objects it refers to by name."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.env: dict[str, Any] = {}

    def ref(self, obj: Any, stem: str = "_o") -> str:
        name = f"{stem}{len(self.env)}"
        self.env[name] = obj
        return name

    def compile(self, names: Iterable[str], env: dict[str, Any]) -> list[Callable]:
        namespace = {**env, **self.env, "_tn": tuple.__new__}
        exec("\n".join(self.lines), namespace)
        return [namespace[name] for name in names]
