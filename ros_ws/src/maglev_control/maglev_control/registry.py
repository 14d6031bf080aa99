"""The control-law registry: a law is a :class:`ControlLaw` subclass registered under its name.

Adding a law (``hinf``, ``mu``, ...) means writing one subclass with ``name``, ``settings_type``
and ``_design`` and decorating it with :func:`register_law`; nothing else branches on law names.

The public :meth:`ControlLaw.design` owns the contract: it checks the plant, the period and the
settings, calls the subclass's ``_design`` and checks that the result fits the plant.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Mapping
from typing import ClassVar, TypeVar

from maglev_control.controller import LinearController
from maglev_control.errors import LawDesignError, LawRegistrationError, SettingsError, UnknownLawError
from maglev_control.plant_info import command_unit
from maglev_control.settings import LawSettings, SettingSpec, describe_settings
from maglev_plant.linear import LinearModel


class ControlLaw(abc.ABC):
    """A method that turns a linearised plant and settings into a :class:`LinearController`.

    Implementers set ``name`` (the value of the node's ``controller`` parameter),
    ``settings_type`` (a frozen :class:`LawSettings` dataclass), ``description``, and implement
    ``_design``. They may override :meth:`default_settings` when defaults depend on the plant.
    ``stabilising`` False marks a law that is not meant to stabilise the plant (``open_loop``):
    :func:`~maglev_control.design.design_controller` then accepts it without a stable nominal loop.
    """

    name: ClassVar[str]
    settings_type: ClassVar[type[LawSettings]]
    description: ClassVar[str] = ""
    stabilising: ClassVar[bool] = True

    @classmethod
    def default_settings(cls, plant: LinearModel | None = None) -> LawSettings:
        """Default settings, possibly adapted to ``plant`` (e.g. its command mode)."""
        return cls.settings_type()

    @classmethod
    def describe_settings(cls, plant: LinearModel | None = None) -> list[SettingSpec]:
        """One :class:`SettingSpec` per setting, defaults from :meth:`default_settings`."""
        unit = command_unit(plant) if plant is not None else None
        return describe_settings(cls.default_settings(plant), unit)

    @classmethod
    def make_settings(
        cls, plant: LinearModel | None = None, values: Mapping[str, object] | None = None
    ) -> LawSettings:
        """Defaults for ``plant`` with ``values`` replaced; raises SettingsError naming a bad field."""
        return cls.default_settings(plant).updated(dict(values or {}))

    def design(
        self, plant: LinearModel, dt_s: float, settings: LawSettings | None = None
    ) -> LinearController:
        """Design the law for ``plant`` at sample period ``dt_s`` (s).

        Parameters
        ----------
        plant
            Linearisation with outputs gaps (m) then currents (A).
        dt_s
            Sample period of the discrete form, s.
        settings
            An instance of ``settings_type``; ``None`` uses :meth:`default_settings` for ``plant``.

        Raises
        ------
        SettingsError
            ``settings`` is of the wrong type or inconsistent with the plant.
        LawDesignError
            The law cannot be designed for this plant.
        """
        if not isinstance(plant, LinearModel):
            raise TypeError(f"plant must be a maglev_plant.linear.LinearModel, not {type(plant).__name__}")
        if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a positive finite period in s, got {dt_s!r}")
        if settings is None:
            settings = self.default_settings(plant)
        if not isinstance(settings, self.settings_type):
            wanted, got = self.settings_type.__name__, type(settings).__name__
            raise SettingsError("settings", f"law {self.name!r} needs {wanted}, got {got}")
        controller = self._design(plant, float(dt_s), settings)
        if controller.n_outputs != plant.n_outputs or controller.n_inputs != plant.n_inputs:
            raise LawDesignError(
                f"law {self.name!r} produced a controller with {controller.n_outputs} outputs/"
                f"{controller.n_inputs} commands for a plant with {plant.n_outputs}/{plant.n_inputs}"
            )
        return controller

    @abc.abstractmethod
    def _design(self, plant: LinearModel, dt_s: float, settings: LawSettings) -> LinearController:
        """Build the controller; inputs are already checked."""


_REGISTRY: dict[str, type[ControlLaw]] = {}

LawT = TypeVar("LawT", bound=type[ControlLaw])


def register_law(cls: LawT) -> LawT:
    """Class decorator registering a :class:`ControlLaw` subclass under ``cls.name``."""
    if not (isinstance(cls, type) and issubclass(cls, ControlLaw)):
        raise LawRegistrationError(f"{cls!r} is not a ControlLaw subclass")
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name.isidentifier():
        raise LawRegistrationError(f"{cls.__name__}.name must be an identifier string, got {name!r}")
    settings_type = getattr(cls, "settings_type", None)
    if not (
        isinstance(settings_type, type)
        and issubclass(settings_type, LawSettings)
        and dataclasses.is_dataclass(settings_type)
    ):
        raise LawRegistrationError(f"{cls.__name__}.settings_type must be a LawSettings dataclass")
    if getattr(cls, "__abstractmethods__", None):
        raise LawRegistrationError(f"{cls.__name__} does not implement {sorted(cls.__abstractmethods__)}")
    existing = _REGISTRY.get(name)
    if existing is not None and existing is not cls:
        raise LawRegistrationError(f"a law named {name!r} is already registered ({existing.__qualname__})")
    _REGISTRY[name] = cls
    return cls


def get_law(name: str) -> ControlLaw:
    """The registered law called ``name``; raises :class:`UnknownLawError` listing the known names."""
    cls = _REGISTRY.get(name)
    if cls is None:
        raise UnknownLawError(name, list_laws())
    return cls()


def list_laws() -> list[str]:
    """Names of the registered laws, sorted."""
    return sorted(_REGISTRY)
