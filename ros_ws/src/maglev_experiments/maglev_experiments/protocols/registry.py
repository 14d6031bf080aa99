"""Protocols by name, and construction from a JSON/YAML mapping with field-naming errors."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import TypeGuard

from maglev_experiments.protocols.base import Protocol, ProtocolError
from maglev_experiments.protocols.coil_sine import CoilSineProtocol
from maglev_experiments.protocols.force_law import ForceLawProtocol
from maglev_experiments.protocols.harmonic import HarmonicProtocol
from maglev_experiments.protocols.impulse import ImpulseProtocol
from maglev_experiments.protocols.step import SetpointProtocol, StepProtocol
from maglev_experiments.protocols.sweep import SweepProtocol

_BUILTIN: tuple[type[Protocol], ...] = (
    CoilSineProtocol,
    ForceLawProtocol,
    HarmonicProtocol,
    ImpulseProtocol,
    SetpointProtocol,
    StepProtocol,
    SweepProtocol,
)
_PROTOCOLS: dict[str, type[Protocol]] = {cls.name: cls for cls in _BUILTIN}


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
        known = ", ".join(list_protocols())
        raise ProtocolError("protocol", f"unknown protocol {name!r}; known: {known}") from None


def _is_number(value: object) -> TypeGuard[int | float]:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _coerce(field: dataclasses.Field, value: object) -> object:
    """JSON/YAML to field type: ints into float fields, lists into tuple fields (of floats), also
    where a field takes either (``float | tuple[float, ...]``)."""
    annotation = str(field.type)  # the modules use ``from __future__ import annotations``
    if "tuple" in annotation and isinstance(value, list):
        value = tuple(value)
    if "float" in annotation:
        if isinstance(value, tuple):
            return tuple(float(v) if _is_number(v) else v for v in value)
        if _is_number(value):
            return float(value)
    return value


def protocol_from_dict(name: str, values: Mapping[str, object]) -> Protocol:
    """Build protocol ``name`` from ``values``; an unknown or missing field is an error naming it."""
    cls = get_protocol(name)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in values:
        if key not in fields:
            expected = ", ".join(sorted(fields))
            raise ProtocolError(key, f"is not a parameter of {name}; expected one of {expected}")
    for key, f in fields.items():
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if required and key not in values:
            raise ProtocolError(key, f"is required by {name}")
    return cls(**{key: _coerce(fields[key], value) for key, value in values.items()})


def protocol_from_recorded(name: str, params: Mapping[str, object]) -> Protocol:
    """The protocol a bag's metadata records (``protocol_params``): its own fields of ``params``, the
    run's additions (``t0_ns``, ``start_sample_index``, ``segments_ns``, ...) left out."""
    fields = {f.name for f in dataclasses.fields(get_protocol(name))}
    return protocol_from_dict(name, {key: value for key, value in params.items() if key in fields})
