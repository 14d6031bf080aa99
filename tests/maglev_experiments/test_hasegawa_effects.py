"""The effects table of the Hasegawa reproduction: its rows come from the rig's parameter set, its trials
are the report's cases with only the simulated plant changed."""

from __future__ import annotations

import json

import pytest

from maglev_experiments.repro.hasegawa2006 import cases as hc
from maglev_experiments.repro.hasegawa2006.effects import PAPER_SET, RIG_SET, case_spec, effects
from maglev_experiments.simulation.trials import ImpulseSpec, Randomisation, TrialSpec, TrialSpecError
from maglev_plant.models import load_model

SPEC_OPTIONS = {"impulse": ImpulseSpec(-0.14, pulse_s=0.005, at_s=0.5, target="actuators"),
                "randomisation": Randomisation(sensor_noise_std_m=5e-6, rest_gap_jitter_m=2e-4),
                "rest_gap_m": 10e-3, "controller_file": "plate_mu.npz", "rate_hz": 1000.0, "duration_s": 1.5,
                "band_m": 1e-4, "hold_s": 0.2, "start": "rest"}


def test_each_row_switches_on_one_effect_with_the_rigs_own_value() -> None:
    rig = load_model("plate_hasegawa", RIG_SET).params
    rows = effects()
    assert rows[0].parameter_set == PAPER_SET and not rows[0].overrides
    assert rows[-1].parameter_set == RIG_SET and not rows[-1].overrides
    singles = {key: value for row in rows[1:5] for key, value in row.overrides.items()}
    assert singles == {"internal_damping_pa_s": 0.0, "eddy_damping_n_s_m": rig.eddy_damping_n_s_m,
                       "amplifier_bandwidth_hz": rig.amplifier_bandwidth_hz, "sensor_filter_hz": rig.sensor_filter_hz}
    assert all(len(row.overrides) == 1 for row in rows[1:5])
    band, every = rows[5].overrides, rows[6].overrides
    assert len(band["mode_x_index"]) == 10 and len(every["mode_x_index"]) == len(rig.index_pairs) == 21
    assert tuple(zip(every["mode_x_index"], every["mode_y_index"], strict=True)) == rig.index_pairs
    # the band's modes are the rig's first ten, the paper's five among them first
    assert tuple(zip(band["mode_x_index"], band["mode_y_index"], strict=True)) == rig.index_pairs[:10]
    for row in rows:  # every row is a plant that loads
        load_model("plate_hasegawa", row.parameter_set, dict(row.overrides))


def test_band_modes_out_of_range_is_refused() -> None:
    with pytest.raises(ValueError, match="band_modes"):
        effects(band_modes=5)


def test_a_case_is_designed_on_the_papers_03mm_plate_and_flown_on_the_effect() -> None:
    row = effects()[5]
    spec = case_spec("lqr-matched", hc.TEST_THICKNESS_M, law_settings={"r": 2.0}, parameter_set=row.parameter_set,
                     overrides=row.overrides, **SPEC_OPTIONS)
    assert spec.law == "lqr" and spec.controller_file is None and dict(spec.law_settings) == {"r": 2.0}
    assert spec.design_parameter_set == PAPER_SET and dict(spec.design_overrides or ()) == {"thickness_m": 0.3e-3}
    assert dict(spec.overrides)["thickness_m"] == hc.TEST_THICKNESS_M and dict(spec.overrides)["drop_gap_m"] == 10e-3
    mu = case_spec("mu", hc.DESIGN_THICKNESS_M, law_settings={"r": 2.0}, **SPEC_OPTIONS)
    assert mu.law == "mu" and mu.controller_file == "plate_mu.npz" and not mu.law_settings
    # a parameter list survives the JSON round trip of a campaign file
    assert TrialSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec


def test_an_override_list_must_hold_numbers() -> None:
    with pytest.raises(TrialSpecError, match=r"overrides\.mode_x_index"):
        case_spec("mu", hc.DESIGN_THICKNESS_M, law_settings={}, overrides={"mode_x_index": [0, {"a": 1}]},
                  **SPEC_OPTIONS)
