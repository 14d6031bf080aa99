"""Hasegawa et al. (2006) sec. 6.3 through the ROS graph: the impulse experiments recorded to bags.

Each recorded case runs the plate plant node and the controller node in lock-step with the
experiment and recorder nodes (``maglev_experiments.rig.session.run_experiment``, the ``impulse``
protocol on all pair voltages at 1 s) and checks the recorded gaps against the ROS-free
``run_loop`` of the same cores, sample by sample.

The controller node designs its law on the model it is given, so a recorded case flies a law
designed for the plate it levitates: the 0.3 mm plate under mu and LQR, and the 0.18 mm plate under
mu (the controller file's feedback, re-centred by the node on that plate's equilibrium, i.e. the
``levitated`` bias). The 0.3 mm LQR on the 0.18 mm plate exists only in the ROS-free trials, where
``TrialSpec.design_overrides`` keeps its 0.3 mm gains.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from maglev_experiments.repro.hasegawa2006 import cases as hc


def plate_parameter_file(out_dir: Path, thickness_m: float) -> Path:
    """The shipped ``hasegawa2006`` set with ``thickness_m`` (m), written as a YAML file both nodes load."""
    from maglev_plant.models.parameter_sets import parameter_set_path

    content = yaml.safe_load(parameter_set_path("hasegawa2006").read_text(encoding="utf-8"))
    content["parameters"]["thickness_m"] = float(thickness_m)
    content["name"] = f"hasegawa2006_h{thickness_m * 1e3:.2f}mm"
    content["notes"] = f"hasegawa2006 with thickness_m = {thickness_m} m (written by maglev repro hasegawa2006)"
    path = out_dir / f"{content['name']}.yaml"
    path.write_text(yaml.safe_dump(content, sort_keys=False), encoding="utf-8")
    return path


def record_case(
    out_dir: Path, law: str, thickness_m: float, settings: dict[str, Any], impulse: dict[str, Any],
    rate_hz: float, *, domain_id: int | None = None,
) -> dict[str, Any]:
    """Record one impulse experiment of ``law`` on the ``thickness_m`` plate; compare with ``run_loop``."""
    from maglev_experiments.analysis.bag_analysis import load_gap
    from maglev_experiments.bags.bulk import read_topic_arrays
    from maglev_experiments.protocols import ImpulseProtocol
    from maglev_experiments.rig.graph import GraphOptions
    from maglev_experiments.rig.session import SessionOptions, private_domain_id, run_experiment
    from maglev_experiments.simulation.runner import design, run_loop
    from maglev_plant.models import load_model

    params_file = plate_parameter_file(out_dir, thickness_m)
    name = f"{law}_h{thickness_m * 1e3:.2f}mm"
    graph = GraphOptions(model="plate_hasegawa", params=str(params_file), controller=law, rate_hz=rate_hz,
                         controller_settings={f"{law}.{k}": v for k, v in settings.items()})
    domain = domain_id if domain_id is not None else private_domain_id()
    session = run_experiment("impulse", impulse, out_dir / name,
                             SessionOptions(graph=graph, attach="never", domain_id=domain))
    entry: dict[str, Any] = {"bag": str(session.bag_dir), "success": session.success, "message": session.message,
                             "samples": session.samples, "wall_s": session.wall_s,
                             "messages_lost": session.recording.get("lost"), "params_file": str(params_file)}
    if not session.success:
        return entry
    arrays = read_topic_arrays(session.bag_dir, load_gap(session.bag_dir).topic)
    order = np.argsort(arrays.stamp_ns, kind="stable")
    stamps, gaps = arrays.stamp_ns[order], arrays.fields["gap_m"][order]
    keep = np.concatenate(([True], np.diff(stamps) != 0))  # lock-step re-sends of a stalled sample
    gaps = gaps[keep]
    model = load_model("plate_hasegawa", str(params_file))
    ref = run_loop(model, design(model, law, rate_hz, settings), rate_hz=rate_hz,
                   duration_s=float(impulse["duration_s"]), protocol=ImpulseProtocol(**impulse))
    n = min(gaps.shape[0], ref.gap_m.shape[0])
    entry["max_gap_difference_vs_ros_free_m"] = float(np.max(np.abs(gaps[:n] - ref.gap_m[:n])))
    entry["recorded_gap_samples"] = int(gaps.shape[0])
    centre = hc.centre_gap_m(model, ref.state)
    entry["peak_centre_m"] = float(np.max(np.abs(centre - 5e-3)))
    return entry


def record_all(out_dir: Path, mu_file: str, impulse_v_s: float, pulse_s: float, at_s: float, duration_s: float,
               rate_hz: float) -> dict[str, Any]:
    """The three recorded cases (module docstring) into ``out_dir / "bags"``."""
    bags = out_dir / "bags"
    bags.mkdir(parents=True, exist_ok=True)
    impulse = {"impulse": impulse_v_s, "pulse_s": pulse_s, "at_s": at_s, "duration_s": duration_s,
               "target": "actuators"}
    cases = [("mu", hc.DESIGN_THICKNESS_M), ("lqr", hc.DESIGN_THICKNESS_M), ("mu", hc.TEST_THICKNESS_M)]
    out: dict[str, Any] = {}
    for law, h in cases:
        settings = {"controller_file": mu_file} if law == "mu" else dict(hc.LQR_SETTINGS)
        out[f"{law} {h * 1e3:.2f} mm"] = record_case(bags, law, h, settings, impulse, rate_hz)
    return out
