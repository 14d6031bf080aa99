"""Parameter sets: the YAML files that fill a model's parameter dataclass, and models built from them.

One set per file, SI units::

    model: ball_inoue
    name: inoue2004_theory
    source: "Inoue et al. 2004, eq. (10)"
    notes: "every choice the paper does not make, and why"
    parameters:
      mass_kg: 0.615
      ...

Every field of the model's dataclass must be present and no other key is accepted, so a
typo cannot pass silently (:mod:`maglev_plant.params` validates each field). The shipped sets
live in ``maglev_plant/params/``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from maglev_plant.errors import ParameterError, UnknownModelError
from maglev_plant.models.base import PlantModel
from maglev_plant.models.registry import model_class

__all__ = [
    "PARAMETER_DIR", "list_parameter_sets", "load_model", "load_parameter_set", "parameter_set_path",
    "read_parameter_file", "write_derived_parameter_set",
]

PARAMETER_DIR = Path(__file__).resolve().parent.parent / "params"
"""Directory of the parameter sets shipped with the package."""

_FILE_KEYS = frozenset({"model", "name", "source", "notes", "parameters"})
_REQUIRED_FILE_KEYS = ("model", "name", "source", "parameters")


def _params_type(model_name: str) -> type:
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
    overrides: Mapping[str, float | str | tuple[float, ...]] | None = None,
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


def read_parameter_file(set_name_or_path: str | Path) -> tuple[Path, dict[str, Any]]:
    """The file of a parameter set (a shipped set's name or a YAML path) and its content, with the
    top-level keys checked (the parameters themselves are checked by :func:`load_parameter_set`)."""
    path = _resolve(set_name_or_path)
    return path, _read_file(path)


def write_derived_parameter_set(
    model_name: str,
    base: str | Path | None,
    overrides: Mapping[str, float | str],
    path: Path | str,
    *,
    derived_by: str = "maglev",
) -> Path:
    """Write ``base`` (a shipped set's name or a YAML path; default: the model's set) with ``overrides``
    to ``path``, validated by building the model from the file; its ``name`` and ``notes`` say what
    changed and ``derived_by`` (e.g. ``"maglev experiment --set"``) who changed it.

    Raises
    ------
    ParameterError
        An override that is not a parameter of the set, or a value the model refuses (named).
    """
    source, content = read_parameter_file(base or model_class(model_name).default_parameter_set)
    unknown = [key for key in overrides if key not in content["parameters"]]
    if unknown:
        raise ParameterError(unknown[0], f"not a parameter of {content.get('name', source.stem)}", source=str(source))
    content["parameters"].update(overrides)
    changes = ", ".join(f"{k}={v:g}" if isinstance(v, float | int) else f"{k}={v}" for k, v in overrides.items())
    content["name"] = f"{content.get('name', source.stem)}+{changes}"
    content["notes"] = f"{content.get('notes', '')}\nDerived by {derived_by}: {changes}."
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump(content, sort_keys=False), encoding="utf-8")
    load_model(model_name, str(out))
    return out


def list_parameter_sets(model_name: str) -> list[str]:
    """Names of the shipped parameter sets whose ``model`` is ``model_name``, sorted."""
    _params_type(model_name)  # raises UnknownModelError for an unknown model
    names = []
    for path in sorted(PARAMETER_DIR.glob("*.yaml")):
        content = yaml.safe_load(path.read_text(encoding="utf-8"))
        if isinstance(content, dict) and content.get("model") == model_name:
            names.append(path.stem)
    return names


def load_model(
    name: str,
    params: str | Path | Any | None = None,
    overrides: Mapping[str, float | str | tuple[float, ...]] | None = None,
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
