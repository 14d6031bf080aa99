"""Hasegawa sec. 6.3 through the ROS graph: a recorded plate impulse equals the ROS-free run."""

from __future__ import annotations

import os

from maglev_control.robust.synthesis import design_controller_file
from maglev_experiments.repro.hasegawa2006.bags import plate_parameter_file, record_case
from maglev_plant.models import load_model


def test_recorded_plate_impulse_equals_the_ros_free_run(tmp_path) -> None:
    mu_file = tmp_path / "plate_mu.npz"
    assert design_controller_file("hasegawa2006", "dk", mu_file, max_iter=1)["success"]
    impulse = {"impulse": -0.14, "pulse_s": 0.005, "at_s": 0.3, "duration_s": 1.0, "target": "actuators"}
    entry = record_case(tmp_path, "mu", 0.18e-3, {"controller_file": str(mu_file)}, impulse, 1000.0,
                        domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    assert entry["success"], entry["message"]
    assert entry["recorded_gap_samples"] == 1001 and entry["messages_lost"] == 0
    assert entry["max_gap_difference_vs_ros_free_m"] < 1e-12  # lock-step: every sample, every sensor
    assert 0.3e-3 < entry["peak_centre_m"] < 3e-3  # the impulse moved the plate centre


def test_parameter_file_holds_the_thickness(tmp_path) -> None:
    path = plate_parameter_file(tmp_path, 0.18e-3)
    assert load_model("plate_hasegawa", str(path)).params.thickness_m == 0.18e-3
