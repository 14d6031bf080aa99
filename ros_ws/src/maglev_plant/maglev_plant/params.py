"""Parameters of the plant models: field specifications and validation.

A model's parameters are a frozen dataclass whose fields carry a specification made with
:func:`quantity`, :func:`count` or :func:`choice`; :func:`validate_fields` (called from the
dataclass's ``__post_init__``) checks every field against it and raises
:class:`~maglev_plant.errors.ParameterError` naming the field.

The YAML parameter sets that fill those dataclasses are read by
:mod:`maglev_plant.models.parameter_sets`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, Literal

from maglev_plant.errors import ParameterError

__all__ = ["choice", "count", "quantity", "sequence", "validate_fields"]

Kind = Literal["finite", "positive", "nonnegative", "count", "choice", "sequence"]
_MAX_BITS = 32


def quantity(unit: str, kind: Kind = "positive", doc: str = "") -> Any:
    """Declare a real-valued dataclass field in ``unit`` that must be finite and, for
    ``kind="positive"`` / ``"nonnegative"``, > 0 / >= 0."""
    return dataclasses.field(metadata={"kind": kind, "unit": unit, "doc": doc})


def count(doc: str = "", maximum: int = _MAX_BITS) -> Any:
    """Declare an integer field in ``[0, maximum]`` (a number of converter bits; 0 = off)."""
    return dataclasses.field(metadata={"kind": "count", "unit": "1", "doc": doc, "maximum": maximum})


def choice(*options: str, doc: str = "") -> Any:
    """Declare a string field that must be one of ``options``."""
    return dataclasses.field(metadata={"kind": "choice", "unit": "", "doc": doc, "choices": options})


def sequence(unit: str, kind: Kind = "finite", doc: str = "", maximum: int = _MAX_BITS) -> Any:
    """Declare a field holding a non-empty list of numbers in ``unit``, each checked as a
    :func:`quantity` of ``kind`` (or a :func:`count` up to ``maximum``); stored as a tuple."""
    meta = {"kind": "sequence", "item_kind": kind, "unit": unit, "doc": doc, "maximum": maximum}
    return dataclasses.field(metadata=meta)


def _is_real(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_field(name: str, value: object, meta: Mapping[str, Any]) -> object:
    """Return ``value`` normalised (float, int or str) or raise ParameterError(name)."""
    kind = meta.get("kind", "finite")
    if kind == "sequence":
        if not isinstance(value, (list, tuple)) or not value:
            raise ParameterError(name, f"must be a non-empty list of numbers, not {value!r}")
        item_meta = {**meta, "kind": meta["item_kind"]}
        return tuple(_check_field(f"{name}[{i}]", item, item_meta) for i, item in enumerate(value))
    if kind == "choice":
        options = meta["choices"]
        if not isinstance(value, str) or value not in options:
            raise ParameterError(name, f"must be one of {list(options)}, not {value!r}")
        return value
    if not _is_real(value):
        raise ParameterError(name, f"must be a number, not {type(value).__name__} {value!r}")
    number = float(value)  # type: ignore[arg-type]
    if not math.isfinite(number):
        raise ParameterError(name, f"must be finite, not {number}")
    if kind == "count":
        if number != int(number) or not 0 <= number <= meta["maximum"]:
            raise ParameterError(name, f"must be an integer in [0, {meta['maximum']}], not {value!r}")
        return int(number)
    if kind == "positive" and number <= 0.0:
        raise ParameterError(name, f"must be > 0 {meta['unit']}, not {number}")
    if kind == "nonnegative" and number < 0.0:
        raise ParameterError(name, f"must be >= 0 {meta['unit']}, not {number}")
    return number


def validate_fields(obj: object) -> None:
    """Check and normalise every field of the frozen dataclass ``obj`` against its spec.

    Raises
    ------
    ParameterError
        Naming the first field that is of the wrong type, non-finite, out of range or
        not one of its choices.
    """
    for fld in dataclasses.fields(obj):  # type: ignore[arg-type]
        if not fld.init:
            continue
        value = _check_field(fld.name, getattr(obj, fld.name), fld.metadata)
        object.__setattr__(obj, fld.name, value)
