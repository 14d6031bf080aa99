"""Tunable settings of a control law: frozen dataclasses whose fields carry their own descriptors.

A law's settings class subclasses :class:`LawSettings` and declares every field with
:func:`setting`, giving its description, unit and range once. The same metadata validates the
values in ``__post_init__`` and produces the :class:`SettingSpec` list the ROS node turns into
``ParameterDescriptor`` objects, so the range a user sees is the range that is enforced.

Units may contain ``{u}``, the command unit of the plant (``A`` in current mode, ``V`` in
voltage mode); :func:`describe_settings` substitutes it when a plant is given.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Self

from maglev_control.errors import SettingsError

SettingValue = float | int | str | bool

_META_KEY = "maglev_setting"


@dataclass(frozen=True)
class SettingSpec:
    """Description of one setting, enough for a ROS ``ParameterDescriptor``.

    ``min``/``max`` are inclusive bounds (``None``: unbounded); ``choices`` lists the allowed
    strings of a string setting (empty otherwise).
    """

    name: str
    default: SettingValue
    description: str
    min: float | None
    max: float | None
    unit: str
    choices: tuple[str, ...] = ()


@dataclass(frozen=True)
class _Meta:
    description: str
    unit: str
    min: float | None
    max: float | None
    choices: tuple[str, ...]


def setting(
    default: SettingValue,
    description: str,
    *,
    unit: str = "",
    min: float | None = None,
    max: float | None = None,
    choices: tuple[str, ...] = (),
) -> Any:
    """Declare a settings field with its default, description, unit and inclusive range."""
    meta = _Meta(description=description, unit=unit, min=min, max=max, choices=tuple(choices))
    return dataclasses.field(default=default, metadata={_META_KEY: meta})


def _meta(f: dataclasses.Field) -> _Meta:
    meta = f.metadata.get(_META_KEY)
    if meta is None:
        raise TypeError(f"settings field {f.name!r} must be declared with setting(...)")
    return meta


def _check(name: str, value: object, default: SettingValue, meta: _Meta) -> SettingValue:
    """Return ``value`` coerced to the type of ``default``; raise SettingsError naming ``name``."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise SettingsError(name, f"expected a bool, got {value!r}")
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise SettingsError(name, f"expected a string, got {value!r}")
        if meta.choices and value not in meta.choices:
            raise SettingsError(name, f"{value!r} is not one of {', '.join(meta.choices)}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SettingsError(name, f"expected a number, got {value!r}")
    if isinstance(default, int) and not isinstance(value, int):
        raise SettingsError(name, f"expected an integer, got {value!r}")
    number = type(default)(value)
    if not math.isfinite(number):
        raise SettingsError(name, f"must be finite, got {value!r}")
    if meta.min is not None and number < meta.min:
        raise SettingsError(name, f"{number!r} is below its minimum {meta.min!r} {meta.unit}".rstrip())
    if meta.max is not None and number > meta.max:
        raise SettingsError(name, f"{number!r} is above its maximum {meta.max!r} {meta.unit}".rstrip())
    return number


@dataclass(frozen=True)
class LawSettings:
    """Base of every law's settings; validates each field against its :func:`setting` metadata."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            current, meta = getattr(self, f.name), _meta(f)
            assert f.default is not dataclasses.MISSING  # setting(...), which _meta checked, gives one
            value = _check(f.name, current, f.default, meta)
            object.__setattr__(self, f.name, value)

    def updated(self, values: Mapping[str, object]) -> Self:
        """Return a copy with ``values`` replaced; unknown names raise SettingsError."""
        known = [f.name for f in dataclasses.fields(self)]
        for name in values:
            if name not in known:
                raise SettingsError(name, f"unknown setting; known: {', '.join(known)}")
        return dataclasses.replace(self, **values)

    def as_dict(self) -> dict[str, SettingValue]:
        """The values by field name (for metadata and logs)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


def describe_settings(settings: LawSettings, command_unit: str | None = None) -> list[SettingSpec]:
    """Specs of every field of ``settings``, with the values of ``settings`` as defaults.

    Parameters
    ----------
    settings
        The settings instance whose values become the defaults (typically a law's
        plant-dependent defaults).
    command_unit
        ``"A"`` or ``"V"`` to substitute for ``{u}`` in units and descriptions; ``None``
        substitutes ``"A or V"``.
    """
    u = command_unit if command_unit is not None else "A or V"
    specs = []
    for f in dataclasses.fields(settings):
        meta = _meta(f)
        specs.append(
            SettingSpec(
                name=f.name,
                default=getattr(settings, f.name),
                description=meta.description.replace("{u}", u),
                min=meta.min,
                max=meta.max,
                unit=meta.unit.replace("{u}", u),
                choices=meta.choices,
            )
        )
    return specs
