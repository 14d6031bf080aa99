"""Protocols by name, and construction from a JSON/YAML mapping with field-naming errors."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from maglev_experiments.protocols.base import Protocol, ProtocolError
from maglev_experiments.protocols.impulse import ImpulseProtocol

_PROTOCOLS: dict[str, type[Protocol]] = {ImpulseProtocol.name: ImpulseProtocol}


def register_protocol(cls: type[Protocol]) -> type[Protocol]:
    """Add a protocol class under its ``name`` (usable as a decorator)."""
    _PROTOCOLS[cls.name] = cls
    return cls


def list_protocols() -> list[str]:
    return sorted(_PROTOCOLS)


def get_protocol(name: str) -> type[Protocol]:
    try:
        return _PROTOCOLS[name]
    except KeyError:
        raise ProtocolError("protocol", f"unknown protocol {name!r}; known: {', '.join(list_protocols())}") from None


def protocol_from_dict(name: str, values: Mapping[str, object]) -> Protocol:
    """Build protocol ``name`` from ``values``; an unknown field is an error naming it."""
    cls = get_protocol(name)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in values:
        if key not in fields:
            raise ProtocolError(key, f"is not a parameter of {name}; expected one of {', '.join(sorted(fields))}")
    converted: dict[str, object] = {}
    for key, value in values.items():
        default = fields[key].default
        if isinstance(default, float) and isinstance(value, (int, float)) and not isinstance(value, bool):
            value = float(value)
        converted[key] = value
    return cls(**converted)
