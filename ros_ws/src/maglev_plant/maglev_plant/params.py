"""Parameter sets of the plant models: field specifications, validation and YAML loading.

A model's parameters are a frozen dataclass whose fields carry a specification made with
:func:`quantity`, :func:`count` or :func:`choice`; :func:`validate_fields` (called from the
dataclass's ``__post_init__``) checks every field against it and raises
:class:`~maglev_plant.errors.ParameterError` naming the field.

Parameter files are YAML, one set per file, SI units::

    model: ball_inoue
    name: inoue2004_theory
    source: "Inoue et al. 2004, eq. (10)"
    notes: "every choice the paper does not make, and why"
    parameters:
      mass_kg: 0.615
      ...

Every field of the model's dataclass must be present and no other key is accepted, so a
typo cannot pass silently. The shipped sets live in ``maglev_plant/params/``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import yaml

from maglev_plant.errors import ParameterError, UnknownModelError

__all__ = [
    "PARAMETER_DIR",
    "choice",
    "count",
    "list_parameter_sets",
    "load_parameter_set",
    "parameter_set_path",
    "quantity",
    "sequence",
    "validate_fields",
]

PARAMETER_DIR = Path(__file__).resolve().parent / "params"
"""Directory of the parameter sets shipped with the package."""

Kind = Literal["finite", "positive", "nonnegative", "count", "choice", "sequence"]
_FILE_KEYS = frozenset({"model", "name", "source", "notes", "parameters"})
_REQUIRED_FILE_KEYS = ("model", "name", "source", "parameters")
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


def _params_type(model_name: str) -> type:
    from maglev_plant.models.registry import model_class  # lazy: models import this module

    return model_class(model_name).params_type


def parameter_set_path(set_name: str) -> Path:
    """Path of the shipped parameter set ``set_name`` (``maglev_plant/params/<set_name>.yaml``)."""
    path = PARAMETER_DIR / f"{set_name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in PARAMETER_DIR.glob("*.yaml"))
        raise UnknownModelError(f"no shipped parameter set {set_name!r}; known: {known}")
    return path


def _read_file(path: Path) -> dict[str, Any]:
    src = str(path)
    try:
        content = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ParameterError("<file>", f"cannot read: {exc.strerror}", source=src) from None
    except yaml.YAMLError as exc:
        raise ParameterError("<file>", f"not valid YAML: {exc}", source=src) from None
    if not isinstance(content, dict):
        raise ParameterError("<file>", "must be a YAML mapping", source=src)
    for key in content:
        if key not in _FILE_KEYS:
            message = f"unknown top-level key (allowed: {sorted(_FILE_KEYS)})"
            raise ParameterError(str(key), message, source=src)
    for key in _REQUIRED_FILE_KEYS:
        if key not in content:
            raise ParameterError(key, "missing top-level key", source=src)
    if not isinstance(content["parameters"], dict):
        raise ParameterError("parameters", "must be a mapping of field: value", source=src)
    return content


def _merge(
    params_type: type, values: Mapping[str, object], overrides: Mapping[str, object], src: str
) -> dict[str, object]:
    names = [f.name for f in dataclasses.fields(params_type) if f.init]
    merged: dict[str, object] = {}
    for key, value in values.items():
        if key not in names:
            raise ParameterError(str(key), f"unknown parameter of {params_type.__name__}", source=src)
        merged[key] = value
    for key, value in overrides.items():
        if key not in names:
            raise ParameterError(str(key), f"unknown parameter of {params_type.__name__}", source="overrides")
        merged[key] = value
    for name in names:
        if name not in merged:
            raise ParameterError(name, "missing parameter", source=src)
    return merged


def load_parameter_set(
    model_name: str,
    set_name_or_path: str | Path,
    overrides: Mapping[str, float | str] | None = None,
) -> Any:
    """Load, override and validate a parameter set of ``model_name``.

    Parameters
    ----------
    model_name
        Registered plant model, e.g. ``"ball_inoue"``.
    set_name_or_path
        Name of a shipped set (``"inoue2004_theory"``) or the path of a YAML file (a
        :class:`~pathlib.Path`, or a string containing a path separator or ending in
        ``.yaml`` / ``.yml``).
    overrides
        ``{field: value}`` replacing file values before validation.

    Returns
    -------
    The model's frozen parameter dataclass (``model_class(model_name).params_type``).

    Raises
    ------
    ParameterError
        A field is missing, unknown, of the wrong type, non-finite, out of range or breaks an
        ordering (``field`` names it, ``source`` the file or ``"overrides"``).
    UnknownModelError
        ``model_name`` or a shipped set name is unknown.
    """
    params_type = _params_type(model_name)
    path = _resolve(set_name_or_path)
    src = str(path)
    content = _read_file(path)
    if content["model"] != model_name:
        message = f"file is for model {content['model']!r}, not {model_name!r}"
        raise ParameterError("model", message, source=src)
    merged = _merge(params_type, content["parameters"], overrides or {}, src)
    try:
        return params_type(**merged)
    except ParameterError as exc:
        where = "overrides" if exc.field in (overrides or {}) else f"{src} + overrides" if overrides else src
        message = str(exc)[len(exc.field) + 2 :]
        raise ParameterError(exc.field, message, source=where) from None


def _resolve(set_name_or_path: str | Path) -> Path:
    if isinstance(set_name_or_path, Path):
        return set_name_or_path
    text = str(set_name_or_path)
    if "/" in text or "\\" in text or text.endswith((".yaml", ".yml")):
        return Path(text)
    return parameter_set_path(text)


def list_parameter_sets(model_name: str) -> list[str]:
    """Names of the shipped parameter sets whose ``model`` is ``model_name``, sorted."""
    _params_type(model_name)  # raises UnknownModelError for an unknown model
    names = []
    for path in sorted(PARAMETER_DIR.glob("*.yaml")):
        content = yaml.safe_load(path.read_text(encoding="utf-8"))
        if isinstance(content, dict) and content.get("model") == model_name:
            names.append(path.stem)
    return names
