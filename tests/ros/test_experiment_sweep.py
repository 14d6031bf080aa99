"""Sweeps and harmonic runs through the recorded lock-step graph, against the ROS-free cores."""

from __future__ import annotations

import numpy as np
import pytest
from experiment_helpers import options, per_sample, unclipped_params

from maglev_experiments.analysis import GapSeries, analyze_bag, analyze_sweep
from maglev_experiments.bags import bag_info
from maglev_experiments.protocols import protocol_from_dict
from maglev_experiments.protocols.experiment_run import samples_for
from maglev_experiments.rig.session import run_experiment, run_experiments
from maglev_experiments.simulation.runner import design, run_loop
from maglev_plant.models import load_model

RATE_HZ = 1000.0
SWEEP = {
    "from_hz": 13.0,
    "to_hz": 12.0,
    "step_hz": -0.5,
    "direction": "both",
    "settle_periods": 6,
    "measure_periods": 6,
    "initial_settle_s": 0.2,
}


def test_recorded_sweep_equals_the_ros_free_run(tmp_path) -> None:
    bag = tmp_path / "sweep"
    feedback = []
    result = run_experiment("sweep", SWEEP, bag, options(RATE_HZ), on_feedback=feedback.append)
    assert result.success, result.message
    assert result.recording["complete"]
    # The ROS-free loop over the same cores, protocol time 0 at sample 0 (the held plant starts there).
    protocol = protocol_from_dict("sweep", SWEEP)
    n = samples_for(protocol.total_duration_s, RATE_HZ)
    model = load_model("ball_inoue")
    ref = run_loop(
        model, design(model, "pd", RATE_HZ), rate_hz=RATE_HZ, duration_s=n / RATE_HZ, protocol=protocol
    )
    index, fields = per_sample(bag, "/gap")
    np.testing.assert_array_equal(index, np.arange(n + 1))
    assert (
        np.max(np.abs(fields["gap_m"][:, 0] - ref.gap_m[:, 0])) < 1e-12
    )  # lock-step: bit for bit in practice
    # Amplitudes from the bag alone = amplitudes of the ROS-free run = what the node published per step.
    from_bag = analyze_bag(bag).result
    stamps = np.round(np.arange(n + 1) * 1e9 / RATE_HZ).astype(np.int64)
    from_ref = analyze_sweep(
        GapSeries("gap", stamps, ref.gap_m[:, 0]), protocol.sweep_steps(), model.equilibrium()[0][0]
    )
    assert [s.step.freq_hz for s in from_bag.steps] == [13.0, 12.5, 12.0, 12.0, 12.5, 13.0]
    np.testing.assert_allclose(
        [s.amplitude_m for s in from_bag.steps], [s.amplitude_m for s in from_ref.steps], rtol=1e-9
    )
    published = result.goals[0].summary["steps"]
    assert [p["amplitude_m"] for p in published] == [s.amplitude_m for s in from_bag.steps]
    assert all(s.amplitude_m > 0.2e-3 for s in from_bag.steps)  # a real forced response (Inoue Fig. 3 scale)
    # Feedback came during the run and ended at 1.
    assert len(feedback) >= 3 and feedback[-1].progress == pytest.approx(1.0)
    info = bag_info(bag)
    assert info["sweep_steps"] == 6 and info["experiment"]["protocol"] == "sweep"


def test_harmonic_run_in_the_period_doubled_range_shows_period_2(tmp_path) -> None:
    # Inoue Figs. 5, 6: on the branch coming from high frequency the T-periodic response doubles its
    # period below C (12.3 -> 12.2 Hz) and a w/2 line appears. The 3 kHz sampled loop of this model
    # doubles between 12.0 and 11.92 Hz (checked with the compiled runner), so: approach the branch
    # from 15 Hz by a short stepped sweep, then a harmonic run at 11.96 Hz, the state carried over.
    rate = 3000.0
    goals = [
        (
            "sweep",
            {
                "from_hz": 15.0,
                "to_hz": 12.5,
                "step_hz": -0.5,
                "direction": "down",
                "settle_periods": 4,
                "measure_periods": 6,
                "initial_settle_s": 0.3,
            },
        ),
        (
            "sweep",
            {
                "from_hz": 12.4,
                "to_hz": 12.01,
                "step_hz": -0.1,
                "direction": "down",
                "settle_periods": 4,
                "measure_periods": 6,
            },
        ),
        ("harmonic", {"freq_hz": 11.96, "n_periods": 48}),
    ]
    bag = tmp_path / "pd"
    result = run_experiments(goals, bag, options(rate, params=unclipped_params(tmp_path)))
    assert result.success, result.message
    steps = analyze_bag(bag).result.steps
    before, harmonic = steps[-2], steps[-1]
    assert harmonic.step.freq_hz == 11.96
    assert harmonic.period.period == 2, harmonic.period.message
    lines = {ln.label: ln.amplitude_m for ln in harmonic.spectrum}
    assert lines["w/2"] > 0.05 * lines["w"] and lines["w/2"] > 50e-6
    assert harmonic.amplitude_m > 2e-3  # on the large-amplitude branch, not the low one (~0.4 mm)
    # At 12.1 Hz, above the doubling, there was no w/2 line yet (the short dwell is not fully settled).
    before_lines = {ln.label: ln.amplitude_m for ln in before.spectrum}
    assert before.step.freq_hz == 12.1 and before_lines["w/2"] < 0.2 * lines["w/2"]
