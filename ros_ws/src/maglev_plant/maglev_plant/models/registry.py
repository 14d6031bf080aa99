"""Registry of plant models: a new model is a :class:`PlantModel` subclass decorated with
:func:`register_model`."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from maglev_plant.errors import ParameterError, UnknownModelError
from maglev_plant.models.base import PlantModel

__all__ = ["list_models", "load_model", "model_class", "register_model"]

_MODELS: dict[str, type[PlantModel]] = {}
M = TypeVar("M", bound=type[PlantModel])


def register_model(cls: M) -> M:
    """Class decorator: register ``cls`` under ``cls.name``."""
    if cls.name in _MODELS and _MODELS[cls.name] is not cls:
        raise ValueError(f"a model named {cls.name!r} is already registered")
    _MODELS[cls.name] = cls
    return cls


def model_class(name: str) -> type[PlantModel]:
    """The model class registered as ``name``."""
    try:
        return _MODELS[name]
    except KeyError:
        raise UnknownModelError(f"no plant model {name!r}; known: {list_models()}") from None


def list_models() -> list[str]:
    """Names of the registered models, sorted."""
    return sorted(_MODELS)


def load_model(
    name: str,
    params: str | Path | Any | None = None,
    overrides: Mapping[str, float | str] | None = None,
) -> PlantModel:
    """Build the model ``name``.

    Parameters
    ----------
    name
        Registered model name (``"ball_inoue"``, ``"ball_hata"``).
    params
        A shipped set name, a YAML path, or a parameter dataclass of the model; default: the
        model's ``default_parameter_set``.
    overrides
        ``{field: value}`` applied before validation.

    Raises
    ------
    UnknownModelError, ParameterError
    """
    from maglev_plant.params import load_parameter_set

    cls = model_class(name)
    if isinstance(params, cls.params_type):
        known = {f.name for f in dataclasses.fields(params)}
        for key in overrides or {}:
            if key not in known:
                message = f"unknown parameter of {cls.params_type.__name__}"
                raise ParameterError(key, message, source="overrides")
        return cls(dataclasses.replace(params, **dict(overrides or {})), source="<direct>")
    chosen = cls.default_parameter_set if params is None else params
    values = load_parameter_set(name, chosen, overrides)
    return cls(values, source=str(chosen))
