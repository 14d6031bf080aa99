"""Controller files: an H-infinity / mu design on disk, and its loader-validator.

Format (``.npz``, loaded with ``allow_pickle=False``; format ``maglev-controller`` v1):

* ``A`` (n, n), ``B`` (n, n_y), ``C`` (n_u, n), ``D`` (n_u, n_y): the continuous-time
  controller ``u_dev = K(s) y_dev`` (positive-feedback convention of ``F_l``), where
  ``y_dev`` are the measurement deviations (``input_names``, e.g. ``gap_error_m`` =
  gap - gap setpoint, in m) and ``u_dev`` the command deviations from the operating point
  (``output_names``, e.g. ``coil_voltage_dev_v`` in V);
* ``plant_A`` (m, m), ``plant_B`` (m, n_u), ``plant_C`` (n_y, m), ``plant_D`` (n_y, n_u):
  the nominal linear plant it was designed for (``u_dev -> y_dev``), used to re-check that
  the controller stabilises the nominal loop;
* ``metadata``: a JSON string with ``format``, ``format_version``, ``kind`` (``"hinf"`` or
  ``"mu"``), ``input_names``, ``output_names``, ``operating_point`` (name with unit ->
  value, e.g. ``gap_m``, ``current_a``, ``voltage_v``), ``plant`` (``model``,
  ``parameter_set``) and ``design`` (problem, method, peaks, orders, history...).

``load_controller_file`` rejects a malformed file, wrong dimensions, non-finite entries
or a controller that does not stabilise its nominal plant with a ``ControllerFileError``
naming the field. ``discretize`` and ``bumpless_state`` help a controller node run it.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control as ct
import numpy as np
from scipy.signal import cont2discrete

from maglev_control.robust.errors import ControllerFileError, DimensionError

FORMAT = "maglev-controller"
FORMAT_VERSION = 1
KINDS = ("hinf", "mu")
_ARRAYS = ("A", "B", "C", "D", "plant_A", "plant_B", "plant_C", "plant_D")


@dataclass(frozen=True)
class ControllerFile:
    """A validated controller file (see the module docstring for every field)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    plant_a: np.ndarray
    plant_b: np.ndarray
    plant_c: np.ndarray
    plant_d: np.ndarray
    kind: str
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    operating_point: dict[str, float]
    plant: dict[str, str] = field(default_factory=dict)
    design: dict[str, Any] = field(default_factory=dict)

    @property
    def order(self) -> int:
        return int(self.a.shape[0])

    def controller(self) -> ct.StateSpace:
        return ct.ss(self.a, self.b, self.c, self.d)

    def nominal_plant(self) -> ct.StateSpace:
        return ct.ss(self.plant_a, self.plant_b, self.plant_c, self.plant_d)

    def closed_loop_poles(self) -> np.ndarray:
        """Poles (rad/s) of the nominal loop ``u = K y``, ``y = G u``."""
        return closed_loop_poles(
            self.plant_a, self.plant_b, self.plant_c, self.plant_d, self.a, self.b, self.c, self.d
        )

    def discretize(self, sample_period_s: float, method: str = "bilinear") -> tuple[np.ndarray, ...]:
        """``(Ad, Bd, Cd, Dd)`` at ``sample_period_s`` (scipy ``cont2discrete`` method)."""
        return discretize(self.a, self.b, self.c, self.d, sample_period_s, method)


def closed_loop_poles(
    pa: np.ndarray,
    pb: np.ndarray,
    pc: np.ndarray,
    pd: np.ndarray,
    ka: np.ndarray,
    kb: np.ndarray,
    kc: np.ndarray,
    kd: np.ndarray,
) -> np.ndarray:
    """Poles of the positive-feedback loop of plant ``(pa..pd)`` and controller ``(ka..kd)``."""
    m, n = pa.shape[0], ka.shape[0]
    nu, ny = kd.shape
    s = np.block([[np.eye(nu), -kd], [-pd, np.eye(ny)]])
    try:
        s_inv = np.linalg.inv(s)
    except np.linalg.LinAlgError:
        raise ControllerFileError(
            "D", "the loop is ill-posed (I - D_plant D_controller is singular)"
        ) from None
    cx = np.block([[np.zeros((nu, m)), kc], [pc, np.zeros((ny, n))]])
    uy = s_inv @ cx
    acl = np.block([[pa, np.zeros((m, n))], [np.zeros((n, m)), ka]]) + np.vstack([pb @ uy[:nu], kb @ uy[nu:]])
    return np.linalg.eigvals(acl) if acl.size else np.zeros(0)


def discretize(
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    d: np.ndarray,
    sample_period_s: float,
    method: str = "bilinear",
) -> tuple[np.ndarray, ...]:
    """Discrete-time ``(Ad, Bd, Cd, Dd)`` of a continuous controller at ``sample_period_s``."""
    if not (np.isfinite(sample_period_s) and sample_period_s > 0):
        raise DimensionError("sample_period_s", f"must be positive and finite, got {sample_period_s}")
    ad, bd, cd, dd, _ = cont2discrete((a, b, c, d), sample_period_s, method=method)
    return ad, bd, cd, dd


def bumpless_state(
    ad: np.ndarray, bd: np.ndarray, cd: np.ndarray, dd: np.ndarray, y_dev: np.ndarray, u_dev: np.ndarray
) -> np.ndarray:
    """Controller state for a bumpless switch: output ``u_dev`` now, as close to rest as possible.

    Solves ``min ||(Ad - I) x + Bd y_dev||`` subject to ``Cd x + Dd y_dev = u_dev`` (the
    law's first output equals the running command; its state is nearly stationary).
    """
    n = ad.shape[0]
    y = np.asarray(y_dev, dtype=float).reshape(-1)
    u = np.asarray(u_dev, dtype=float).reshape(-1)
    if n == 0:
        return np.zeros(0)
    rhs_eq = u - dd @ y
    # KKT system of the equality-constrained least squares
    m = ad - np.eye(n)
    kkt = np.block([[2.0 * m.T @ m, cd.T], [cd, np.zeros((cd.shape[0], cd.shape[0]))]])
    rhs = np.concatenate([-2.0 * m.T @ (bd @ y), rhs_eq])
    sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
    return sol[:n]


def _array(data: Any, name: str, path: str) -> np.ndarray:
    if name not in data.files:
        raise ControllerFileError(name, "is missing", path=path)
    arr = data[name]
    if arr.dtype.kind not in "fiu" or arr.ndim != 2:
        raise ControllerFileError(
            name, f"must be a 2-D real array, got dtype {arr.dtype} and shape {arr.shape}", path=path
        )
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise ControllerFileError(name, "has non-finite entries", path=path)
    return arr


def _shape(arr: np.ndarray, name: str, expected: tuple[int, int], path: str) -> None:
    if arr.shape != expected:
        raise ControllerFileError(name, f"has shape {arr.shape}, expected {expected}", path=path)


def load_controller_file(path: str | Path, *, check_stability: bool = True) -> ControllerFile:
    """Load and validate a controller file; raise ``ControllerFileError`` naming the bad field."""
    p = str(path)
    try:
        data = np.load(p, allow_pickle=False)
    except FileNotFoundError:
        raise ControllerFileError("file", "does not exist", path=p) from None
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise ControllerFileError("file", f"is not a readable .npz file ({exc})", path=p) from None
    with data:
        arrays = {name: _array(data, name, p) for name in _ARRAYS}
        if "metadata" not in data.files:
            raise ControllerFileError("metadata", "is missing", path=p)
        try:
            meta = json.loads(str(data["metadata"]))
        except (ValueError, TypeError) as exc:
            raise ControllerFileError("metadata", f"is not valid JSON ({exc})", path=p) from None
    if not isinstance(meta, dict):
        raise ControllerFileError("metadata", "must be a JSON object", path=p)
    if meta.get("format") != FORMAT:
        raise ControllerFileError(
            "metadata.format", f"must be {FORMAT!r}, got {meta.get('format')!r}", path=p
        )
    if meta.get("format_version") != FORMAT_VERSION:
        raise ControllerFileError(
            "metadata.format_version", f"must be {FORMAT_VERSION}, got {meta.get('format_version')!r}", path=p
        )
    if meta.get("kind") not in KINDS:
        raise ControllerFileError(
            "metadata.kind", f"must be one of {KINDS}, got {meta.get('kind')!r}", path=p
        )
    a, b, c, d = arrays["A"], arrays["B"], arrays["C"], arrays["D"]
    n = a.shape[0]
    _shape(a, "A", (n, n), p)
    nu, ny = d.shape
    _shape(b, "B", (n, ny), p)
    _shape(c, "C", (nu, n), p)
    pa = arrays["plant_A"]
    m = pa.shape[0]
    _shape(pa, "plant_A", (m, m), p)
    _shape(arrays["plant_B"], "plant_B", (m, nu), p)
    _shape(arrays["plant_C"], "plant_C", (ny, m), p)
    _shape(arrays["plant_D"], "plant_D", (ny, nu), p)
    names = {}
    for key, size in (("input_names", ny), ("output_names", nu)):
        val = meta.get(key)
        if not isinstance(val, list) or len(val) != size or not all(isinstance(x, str) for x in val):
            raise ControllerFileError(
                f"metadata.{key}", f"must list {size} signal names, got {val!r}", path=p
            )
        names[key] = tuple(val)
    op = meta.get("operating_point")
    if not isinstance(op, dict) or not op:
        raise ControllerFileError("metadata.operating_point", "must be a non-empty object", path=p)
    for key, val in op.items():
        if not isinstance(val, int | float) or not np.isfinite(val):
            raise ControllerFileError(
                f"metadata.operating_point.{key}", f"must be a finite number, got {val!r}", path=p
            )
    cf = ControllerFile(
        a,
        b,
        c,
        d,
        pa,
        arrays["plant_B"],
        arrays["plant_C"],
        arrays["plant_D"],
        meta["kind"],
        names["input_names"],
        names["output_names"],
        {k: float(v) for k, v in op.items()},
        dict(meta.get("plant", {})),
        dict(meta.get("design", {})),
    )
    if check_stability:
        poles = cf.closed_loop_poles()
        if poles.size and np.max(poles.real) >= 0:
            raise ControllerFileError(
                "stability",
                f"the controller does not stabilise its nominal plant "
                f"(closed-loop pole at {poles[np.argmax(poles.real)]:.4g} rad/s)",
                path=p,
            )
    return cf


def save_controller_file(
    path: str | Path,
    controller: ct.StateSpace,
    plant: ct.StateSpace,
    *,
    kind: str,
    input_names: tuple[str, ...],
    output_names: tuple[str, ...],
    operating_point: dict[str, float],
    plant_info: dict[str, str] | None = None,
    design: dict[str, Any] | None = None,
) -> Path:
    """Write a controller file (and check it loads back); returns the path written."""
    if kind not in KINDS:
        raise ControllerFileError("metadata.kind", f"must be one of {KINDS}, got {kind!r}")
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "kind": kind,
        "input_names": list(input_names),
        "output_names": list(output_names),
        "operating_point": {k: float(v) for k, v in operating_point.items()},
        "plant": dict(plant_info or {}),
        "design": _jsonable(design or {}),
    }
    out = Path(path)
    with open(out, "wb") as fh:
        np.savez(
            fh,
            A=controller.A,
            B=controller.B,
            C=controller.C,
            D=controller.D,
            plant_A=plant.A,
            plant_B=plant.B,
            plant_C=plant.C,
            plant_D=plant.D,
            metadata=np.array(json.dumps(meta)),
        )
    load_controller_file(out)
    return out


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj
