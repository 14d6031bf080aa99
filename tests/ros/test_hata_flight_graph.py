"""A chapter-8 flight of a controller file on the ball_hata plant node, through the ROS graph."""

from __future__ import annotations

import os

import numpy as np
import pytest

from maglev_control.robust.synthesis import design_controller_file
from maglev_experiments.analysis.bag_analysis import load_gap
from maglev_experiments.repro.hata1998.flights import FlightOptions, fly


@pytest.fixture(scope="module")
def k_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("k") / "k_add.npz"
    assert design_controller_file("hata1998-additive", "dk", path, max_iter=1)["success"]
    return path


def test_flight_through_the_graph_reports_table_8_2(k_file, tmp_path) -> None:
    opts = FlightOptions(rate_hz=5000.0, setpoints_m=(5.0e-3, 4.1e-3), hold_s=0.4, step_s=0.15, recover_s=0.15,
                         tail_s=0.1)
    result = fly(k_file, tmp_path / "bag", opts, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    assert result.success, result.message
    assert [r["setpoint_m"] for r in result.rows] == [5.0e-3, 4.1e-3]
    n_goals = 2 * 3
    assert result.samples == round(2 * (0.4 + 2 * (0.15 + 0.15 + 0.05)) * 5000) and n_goals == 6
    for row in result.rows:
        assert abs(row["average_m"] - row["setpoint_m"]) < 20e-6
        # both directions of the 2.85-weight step are held (the controller may command beyond +-50 V)
        assert 0.2e-3 < row["width_up_m"] < 2.5e-3 and 0.2e-3 < row["width_down_m"] < 2.5e-3
    gap = load_gap(result.bag_dir)  # every sample of the flight is in the bag
    assert gap.gap_m.shape[0] == result.samples + 1
    assert np.all(np.isfinite(gap.gap_m))
