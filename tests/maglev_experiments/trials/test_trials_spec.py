"""TrialSpec: validation naming the field, registry checks, JSON round trip."""

from __future__ import annotations

import json

import pytest
from trial_fixtures import hata_spec

from maglev_experiments.simulation.trials import ImpulseSpec, Randomisation, TrialSpec, TrialSpecError


def test_json_round_trip_gives_an_equal_spec() -> None:
    spec = hata_spec(overrides={"mass_kg": 1.05}, law_settings={})
    text = json.dumps(spec.to_dict())
    again = TrialSpec.from_dict(json.loads(text))
    assert again == spec
    assert again.overrides == (("mass_kg", 1.05),)
    assert isinstance(again.impulse, ImpulseSpec) and isinstance(again.randomisation, Randomisation)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"model": "no_such_plant"}, "model"),
        ({"law": "no_such_law"}, "law"),
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"rate_hz": float("nan")}, "rate_hz"),
        ({"band_m": -1e-6}, "band_m"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"duration_s": 0.15}, "duration_s"),  # impulse at 0.1 s + jitter + pulse + hold 0.1 s > 0.15 s
        ({"hold_s": 0.001}, "hold_s"),
        ({"overrides": {"no_such_parameter": 1.0}}, "overrides.no_such_parameter"),
        ({"overrides": {"mass_kg": [[1.0]]}}, "overrides.mass_kg"),  # numbers or a list of numbers, not lists
        ({"impulse": 0.5}, "impulse"),
    ],
)
def test_bad_field_raises_naming_it(changes: dict, field: str) -> None:
    with pytest.raises(TrialSpecError, match=f"^{field}:") as info:
        hata_spec(**changes)
    assert info.value.field == field


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"sensor_noise_std_m": -1e-6}, "randomisation.sensor_noise_std_m"),
        ({"impulse_jitter_samples": 1.5}, "randomisation.impulse_jitter_samples"),
        ({"resistance_drift": 0.06, "resistance_field": "resistance_ohm"}, "randomisation.resistance_drift"),
        ({"resistance_drift": 0.01}, "randomisation.resistance_field"),
        ({"initial_gap_offset_m": float("inf")}, "randomisation.initial_gap_offset_m"),
    ],
)
def test_bad_randomisation_raises_naming_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(TrialSpecError, match=f"^{field}:"):
        Randomisation(**kwargs)


def test_resistance_field_must_exist_on_the_model() -> None:
    # ball_inoue is current-commanded: it has no coil resistance to drift.
    random = Randomisation(resistance_drift=0.05, resistance_field="resistance_ohm")
    with pytest.raises(TrialSpecError, match=r"^randomisation\.resistance_field: 'resistance_ohm' is no"):
        hata_spec(model="ball_inoue", law="pd", randomisation=random)


@pytest.mark.parametrize(("kwargs", "field"), [({"impulse": 0.1, "pulse_s": 0.0}, "impulse.pulse_s"),
                                                ({"impulse": 0.1, "target": "plate"}, "impulse.target"),
                                                ({"impulse": float("nan")}, "impulse.impulse")])
def test_bad_impulse_raises_naming_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(TrialSpecError, match=f"^{field}:"):
        ImpulseSpec(**kwargs)


def test_from_dict_rejects_unknown_keys() -> None:
    d = hata_spec().to_dict()
    d["randomisation"]["noise"] = 1.0
    with pytest.raises(TrialSpecError, match=r"^randomisation.noise: is no field"):
        TrialSpec.from_dict(d)


def test_controller_file_becomes_the_law_setting() -> None:
    spec = hata_spec(law="mu", controller_file="/tmp/k.npz")
    assert spec.settings_dict() == {"controller_file": "/tmp/k.npz"}
