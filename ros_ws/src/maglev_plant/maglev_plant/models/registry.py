"""Registry of plant models: a new model is a :class:`PlantModel` subclass decorated with
:func:`register_model`."""

from __future__ import annotations

from typing import TypeVar

from maglev_plant.errors import UnknownModelError
from maglev_plant.models.base import PlantModel

__all__ = ["list_models", "model_class", "register_model"]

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
