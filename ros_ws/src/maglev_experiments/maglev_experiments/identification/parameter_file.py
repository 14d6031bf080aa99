"""An identified parameter set: the recorded rig's set with what the recordings measured put in.

``maglev identify model`` writes it in the toolkit's own format (``maglev_plant/params/*.yaml``:
``model``, ``name``, ``source``, ``notes``, ``parameters``), so ``--params FILE`` takes it anywhere a
shipped set goes. From the force law: ``force_constant_n_m2_a2`` (k) and ``gap_offset_m`` (x0); from
the coil: ``resistance_ohm`` (R0) and ``inductance_h`` (L0), with ``coil_model: A`` (Hata's nominal
model (5.6) has a constant L). Every other value is the base set's. The notes record the bags, the
estimates with their intervals and what was kept, so the file says where each number came from.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from maglev_experiments.identification.errors import IdentificationInputError
from maglev_experiments.identification.workflow import CoilIdentification, ForceLawIdentification

__all__ = ["identified_parameter_set", "write_parameter_set"]


def _interval(value: float, ci: tuple[float, float] | list[float], unit: str, scale: float = 1.0) -> str:
    return f"{value * scale:.5g} {unit} (95 % CI {ci[0] * scale:.5g} .. {ci[1] * scale:.5g})"


def identified_parameter_set(base: str | Path, *, model: str, force_law: ForceLawIdentification | None = None,
                             coil: CoilIdentification | None = None, name: str | None = None) -> dict[str, Any]:
    """The content of the identified set: ``base`` (a shipped set name or a YAML path, of ``model``)
    with the identified values. At least one of ``force_law``, ``coil``; a failed one is refused.

    Raises
    ------
    IdentificationInputError
        Nothing identified, a failed identification, or a base set of another model.
    """
    from maglev_plant.models.parameter_sets import read_parameter_file

    if force_law is None and coil is None:
        raise IdentificationInputError("bags", "no force-law and no coil recording: nothing to put in a parameter set")
    for label, result in (("force law", force_law), ("coil", coil)):
        if result is not None and not result.success:
            message = result.line.message if isinstance(result, ForceLawIdentification) else result.parameters.message
            raise IdentificationInputError("bags", f"the {label} identification failed: {message}")
    path, content = read_parameter_file(base)
    if content.get("model") != model:
        raise IdentificationInputError("base", f"{path} is a {content.get('model')} set, not {model}")
    parameters = dict(content["parameters"])
    lines = [f"Identified by maglev identify model from {path.name} ({content.get('name', '')})."]
    changed: dict[str, float | str] = {}
    if force_law is not None:
        fit = force_law.line
        changed.update(force_constant_n_m2_a2=float(fit.k_n_m2_a2), gap_offset_m=float(fit.x0_m))
        points = sum(d.success for d in force_law.drop_offs)
        lines.append(
            f"Force law (Hata 5.1.1, least-squares line of eq. 5.2 through {points} drop-off currents, weight "
            f"{force_law.constants.weight_n:.5g} N from {force_law.constants.source}): "
            f"k = {_interval(fit.k_n_m2_a2, fit.k_n_m2_a2_ci, 'N m^2/A^2')}, "
            f"x0 = {_interval(fit.x0_m, fit.x0_m_ci, 'mm', 1e3)}; bags: {', '.join(str(b) for b in force_law.bags)}.")
        if force_law.selection is not None:
            lines.append(f"Appendix-B law (B.11) against the ideal one: {force_law.selection.message}")
    if coil is not None:
        p = coil.parameters
        changed.update(resistance_ohm=float(p.resistance_ohm), inductance_h=float(p.inductance_h), coil_model="A")
        lines.append(
            f"Coil (Hata 5.1.3, sine test through r = {coil.series_resistor_ohm:g} ohm, mean of the "
            f"{p.n_nominal} points at or below {p.nominal_below_hz:g} Hz): "
            f"L0 = {_interval(p.inductance_h, p.inductance_h_ci, 'H')}, "
            f"R0 = {_interval(p.resistance_ohm, p.resistance_ohm_ci, 'ohm')}; over all frequencies "
            f"L {p.inductance_min_h:.4g} .. {p.inductance_max_h:.4g} H, R {p.resistance_min_ohm:.4g} .. "
            f"{p.resistance_max_ohm:.4g} ohm; coil_model A (constant L, the nominal model 5.6); "
            f"bags: {', '.join(str(b) for b in coil.bags)}.")
    missing = [key for key in changed if key not in parameters]
    if missing:
        raise IdentificationInputError("base", f"{path} has no {missing[0]}: not a set of a voltage-driven ball")
    kept = sorted(set(parameters) - set(changed))
    lines.append(f"Kept from the base set: {', '.join(kept)}.")
    parameters.update(changed)
    return {
        "model": model,
        "name": name or f"{content.get('name', path.stem)}_identified",
        "source": f"maglev identify model (base: {content.get('source', path.name)})",
        "notes": " ".join(lines) + (f"\nBase set notes: {content['notes']}" if content.get("notes") else ""),
        "parameters": parameters,
    }


def write_parameter_set(content: Mapping[str, Any], path: Path | str) -> Path:
    """Write ``content`` as YAML and check it by building the model from the file (a ParameterError
    names the field a value broke, e.g. an equilibrium current outside the amplifier's range)."""
    from maglev_plant.models import load_model

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump(dict(content), sort_keys=False, width=100), encoding="utf-8")
    load_model(str(content["model"]), str(out))
    return out
