"""Small helpers shared by the CLI command modules: validation at the edge, output.

Bad input is refused here, before anything starts, with a message that names the option and its
unit: the argparse types (:func:`real`, :func:`count`, :func:`input_file`, ...) for single
options, :func:`parse_range`, :func:`load_plant` and :func:`check_law_settings` for what needs
more than one string. :mod:`maglev_experiments.cli.main` prints every error as one line.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

__all__ = [
    "MAX_ROS_DOMAIN_ID", "CliError", "bag_directory",
    "check_law_settings", "check_ros_domain_id", "count", "emit", "input_file", "jsonable", "load_plant",
    "new_directory", "node_name", "one_line", "output_directory", "output_file", "parse_assignments", "parse_range",
    "parse_settings", "port_number", "power_of_two", "progress_option", "real", "split_law_settings",
]

#: The DDS domains ROS 2 can use (the RTPS port of a higher domain overflows).
MAX_ROS_DOMAIN_ID = 232


class CliError(Exception):
    """A user error: printed as one line, exit status ``exit_code`` (2; a subclass may say otherwise)."""

    exit_code: int = 2


# -- argparse types: ``type=real("Hz", gt=0)``; argparse puts the option name in front --------------


def real(unit: str, *, gt: float | None = None, ge: float | None = None, le: float | None = None,
         lt: float | None = None) -> Callable[[str], float]:
    """An argparse type: a finite float within the given bounds, in ``unit`` (named in the message)."""
    bounds = [f"{op} {b:g}" for op, b in ((">", gt), (">=", ge), ("<=", le), ("<", lt)) if b is not None]
    wanted = "a finite number" + (f" {' and '.join(bounds)}" if bounds else "") + (f", in {unit}" if unit else "")

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}") from None
        if not (math.isfinite(value) and (gt is None or value > gt) and (ge is None or value >= ge)
                and (le is None or value <= le) and (lt is None or value < lt)):
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
        return value

    parse.__name__ = "number"
    return parse


def count(minimum: int = 0, *, maximum: int | None = None, what: str = "") -> Callable[[str], int]:
    """An argparse type: a whole number ``>= minimum`` (and ``<= maximum``); ``what`` says of what."""
    wanted = f"a whole number >= {minimum}" + (f" and <= {maximum}" if maximum is not None else "")
    wanted += f" ({what})" if what else ""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}") from None
        if value < minimum or (maximum is not None and value > maximum):
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
        return value

    parse.__name__ = "count"
    return parse


def power_of_two(text: str) -> int:
    """An argparse type: 1, 2, 4, 8, ... (an orbit period in forcing periods)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1 or value & (value - 1):
        raise argparse.ArgumentTypeError(f"expected 1, 2, 4, 8, ... (forcing periods), got {text!r}")
    return value


def input_file(text: str) -> Path:
    """An argparse type: an existing regular file."""
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text}: is a directory, not a file" if path.is_dir()
                                         else f"{text}: not a regular file")
    return path


def bag_directory(text: str) -> Path:
    """An argparse type: an existing, non-empty directory (a bag or what is left of one)."""
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{text}: no such directory")
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a file, not a bag directory")
    if not any(path.iterdir()):
        raise argparse.ArgumentTypeError(f"{text}: is empty, not a bag (no metadata.yaml, no .mcap file)")
    return path


def output_directory(text: str) -> Path:
    """An argparse type: a directory to write into (may not exist yet; must not be a file)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: exists and is not a directory")
    parent = next((p for p in path.absolute().parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: {parent} is not a directory")
    return path


def new_directory(text: str) -> Path:
    """An argparse type: a directory to create (it must not exist; a bag is never overwritten)."""
    path = Path(text)
    if path.exists():
        raise argparse.ArgumentTypeError(f"{text}: exists already; a bag is never overwritten")
    return output_directory(text)


def output_file(text: str) -> Path:
    """An argparse type: a file to write (its directory must exist; it must not be a directory)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a directory, not a file")
    if not path.absolute().parent.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: no directory {path.absolute().parent}")
    return path


_NODE_NAME = re.compile(r"/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*")


def node_name(text: str) -> str:
    """An argparse type: a ROS node name (``/maglev_controller``, ``ns/node``)."""
    if not _NODE_NAME.fullmatch(text):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a ROS node name (letters, digits and _, not starting with a digit, "
            "namespaces separated by /)")
    return text


# -- composite options -----------------------------------------------------------------------------


def parse_range(text: str, option: str, unit: str, *, positive: bool = False) -> tuple[float, float]:
    """``"8:16"`` -> (8.0, 16.0): finite, FROM < TO (and FROM > 0 when ``positive``); errors name ``option``."""
    lo_text, sep, hi_text = text.partition(":")
    try:
        if not sep:
            raise ValueError
        lo, hi = float(lo_text), float(hi_text)
    except ValueError:
        raise CliError(f"{option} {text!r}: expected FROM:TO (numbers, in {unit})") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise CliError(f"{option} {text!r}: FROM and TO must be finite ({unit})")
    if positive and lo <= 0:
        raise CliError(f"{option} {text!r}: FROM must be > 0 {unit}")
    if lo >= hi:
        kind = "empty" if lo == hi else "reversed"
        raise CliError(f"{option} {text!r}: the range is {kind}; FROM must be below TO ({unit})")
    return lo, hi


def parse_assignments(items: list[str] | None, *, option: str = "--set") -> dict[str, float]:
    """``["mass_kg=0.6", ...]`` -> ``{"mass_kg": 0.6}``; the error names the bad item."""
    out: dict[str, float] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise CliError(f"{option} {item!r}: expected name=value")
        try:
            number = float(value)
        except ValueError:
            raise CliError(f"{option} {item!r}: {value!r} is not a number") from None
        if not math.isfinite(number):
            raise CliError(f"{option} {item!r}: the value must be finite")
        out[name.strip()] = number
    return out


def parse_settings(items: list[str] | None, *, option: str = "--set") -> dict[str, float | str | bool]:
    """Law settings ``["pd.kp=1400", "mu.controller_file=k.npz"]``: numbers as float, ``true``/``false``
    as bool, anything else as text (a file name); the error names the bad item."""
    out: dict[str, float | str | bool] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value:
            raise CliError(f"{option} {item!r}: expected name=value")
        try:
            number = float(value)
        except ValueError:
            lowered = value.strip().lower()
            out[name.strip()] = lowered == "true" if lowered in ("true", "false") else value
            continue
        if not math.isfinite(number):
            raise CliError(f"{option} {item!r}: the value must be finite")
        out[name.strip()] = number
    return out


def split_law_settings(values: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """``{"mass_kg": .., "pd.kp": ..}`` -> model overrides, and settings per law."""
    model: dict[str, Any] = {}
    laws: dict[str, dict[str, Any]] = {}
    for name, value in values.items():
        law, dot, setting = name.partition(".")
        if dot:
            laws.setdefault(law, {})[setting] = value
        else:
            model[name] = value
    return model, laws


def one_line(text: str) -> str:
    """``text`` on one line: its non-blank lines, stripped, joined by "; "."""
    return "; ".join(line.strip() for line in text.splitlines() if line.strip())


def _message(exc: Exception, field: str, source: str | None = None) -> str:
    """An error's message without its ``field[ in source]: `` prefix."""
    text = str(exc)
    prefix = field + (f" in {source}" if source else "") + ": "
    return text[len(prefix):] if text.startswith(prefix) else text


def load_plant(model: str, params: str | None = None, overrides: Mapping[str, float] | None = None, *,
               model_option: str = "--model", params_option: str = "--params", set_option: str = "--set") -> Any:
    """The plant model ``model`` (``--params`` set or file, ``--set`` overrides); errors name the option."""
    from maglev_plant.errors import ParameterError, UnknownModelError
    from maglev_plant.models import load_model, model_class

    try:
        model_class(model)
    except UnknownModelError as exc:
        raise CliError(f"{model_option}: {exc}") from None
    if params and ("/" in params or params.endswith((".yaml", ".yml"))):
        path = Path(params)
        if not path.is_file():
            raise CliError(f"{params_option} {params}: " + ("is a directory, not a parameter file"
                                                            if path.is_dir() else "no such file"))
    try:
        return load_model(model, params or None, overrides)
    except UnknownModelError as exc:
        raise CliError(f"{params_option}: {exc}") from None
    except ParameterError as exc:
        if exc.source == "overrides":
            raise CliError(f"{set_option} {exc.field}: {_message(exc, exc.field, exc.source)}") from None
        where = params or model_class(model).default_parameter_set
        field = "" if exc.field == "<file>" else f"{exc.field}: "
        raise CliError(f"{params_option} {where}: {field}{_message(exc, exc.field, exc.source)}") from None


def check_law_settings(plant_model: Any, controller: str | None, settings: Mapping[str, Mapping[str, Any]], *,
                       controller_option: str = "--controller", set_option: str = "--set") -> None:
    """Refuse an unknown ``controller`` or law, and any setting its law does not accept (named)."""
    from maglev_control import SettingsError, UnknownLawError, get_law
    from maglev_control.plant_info import command_unit

    if controller is not None:
        try:
            get_law(controller)
        except UnknownLawError as exc:
            raise CliError(f"{controller_option}: {exc}") from None
    lin = plant_model.linearize() if settings else None
    for law_name, values in settings.items():
        try:
            law = get_law(law_name)
        except UnknownLawError as exc:
            raise CliError(f"{set_option} {law_name}.{next(iter(values), '')}: {exc}") from None
        assert lin is not None  # settings is not empty, so the plant was linearized above
        try:
            law.make_settings(lin, dict(values))
        except SettingsError as exc:
            message = _message(exc, exc.field).replace("{u}", command_unit(lin))  # (the unit is a template)
            raise CliError(f"{set_option} {law_name}.{exc.field}: {message}") from None


def check_ros_domain_id(value: str | int | None = None, *, option: str = "ROS_DOMAIN_ID") -> int | None:
    """The DDS domain ``value`` (default: the ``ROS_DOMAIN_ID`` environment variable) checked, or None."""
    text = os.environ.get("ROS_DOMAIN_ID", "") if value is None else str(value)
    if not text.strip():
        return None
    try:
        domain = int(text)
    except ValueError:
        domain = -1
    if not 0 <= domain <= MAX_ROS_DOMAIN_ID:
        raise CliError(f"{option}={text!r}: must be a whole number 0-{MAX_ROS_DOMAIN_ID} (the DDS domain)")
    return domain


# -- output ------------------------------------------------------------------------------------------


def jsonable(value: Any) -> Any:
    """numpy arrays/scalars and complex numbers to plain JSON types ([re, im] for complex)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, complex):
        return [value.real, value.imag]
    np = sys.modules.get("numpy")  # a numpy value exists only once numpy is imported: not imported here
    if np is None:
        return value
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.complexfloating):
        return [float(value.real), float(value.imag)]
    if isinstance(value, np.generic):
        return value.item()
    return value


_Result = TypeVar("_Result", bound=Mapping[str, Any])


def emit(result: _Result, as_json: bool, text: Callable[[_Result], str] | None = None) -> None:
    """Print ``result`` as JSON (for scripts) or through ``text`` (for people)."""
    if as_json or text is None:
        json.dump(jsonable(result), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(text(result).rstrip("\n") + "\n")


def port_number(text: str) -> int:
    """argparse type: a TCP port, 0..65535 (0: any free port)."""
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"must be 0..65535 (0: any free port), not {port}")
    return port


def progress_option(p: argparse.ArgumentParser) -> None:
    """``--progress``: bars on stderr even when it is not a terminal, and under ``--json`` (main sets
    the policy from it: :func:`maglev_experiments.progress.progress_policy`)."""
    p.add_argument("--progress", action="store_true",
                   help="progress bars on stderr even when it is not a terminal or with --json")
