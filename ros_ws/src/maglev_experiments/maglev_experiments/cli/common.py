"""Small helpers shared by the CLI command modules: output, --set parsing, errors."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def parse_assignments(items: list[str] | None, *, option: str = "--set") -> dict[str, float]:
    """``["mass_kg=0.6", ...]`` -> ``{"mass_kg": 0.6}``; the error names the bad item."""
    out: dict[str, float] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name:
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
        if not sep or not name or not value:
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


def jsonable(value: Any) -> Any:
    """numpy arrays/scalars and complex numbers to plain JSON types ([re, im] for complex)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (complex, np.complexfloating)):
        return [float(value.real), float(value.imag)]
    if isinstance(value, np.generic):
        return value.item()
    return value


def emit(result: Mapping[str, Any], as_json: bool, text: Callable[[Mapping[str, Any]], str] | None = None) -> None:
    """Print ``result`` as JSON (for scripts) or through ``text`` (for people)."""
    if as_json or text is None:
        json.dump(jsonable(result), sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(text(result).rstrip("\n") + "\n")


def progress(label: str, done: float, total: float, *, started_s: float, now_s: float) -> None:
    """One-line progress bar with ETA on stderr (only when stderr is a terminal or forced)."""
    frac = 0.0 if total <= 0 else min(max(done / total, 0.0), 1.0)
    width = 30
    bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
    elapsed = now_s - started_s
    eta = (elapsed / frac - elapsed) if frac > 0 else float("nan")
    eta_text = f"{eta:5.1f} s" if math.isfinite(eta) else "  ?  s"
    sys.stderr.write(f"\r{label} [{bar}] {frac * 100:5.1f} %  ETA {eta_text}")
    if frac >= 1.0:
        sys.stderr.write("\n")
    sys.stderr.flush()
