"""One trial: drawn conditions, the noisy loop against the reference loop, success and failure reasons."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from trial_fixtures import hata_spec, inoue_spec

from maglev_experiments.protocols import ImpulseProtocol
from maglev_experiments.simulation.runner import design, run_loop
from maglev_experiments.simulation.trials import (
    FailureReason,
    ImpulseSpec,
    Randomisation,
    TrialSpec,
    TrialSpecError,
    draw_conditions,
    pulse_samples,
    run_trial,
    settling,
)
from maglev_plant.models import load_model


def test_same_index_same_conditions_different_index_different() -> None:
    spec = hata_spec()
    a, noise_a = draw_conditions(spec, 4, 1)
    b, noise_b = draw_conditions(spec, 4, 1)
    c, noise_c = draw_conditions(spec, 5, 1)
    assert a == b and np.array_equal(noise_a, noise_b)
    assert a.resistance_scale != c.resistance_scale
    assert a.initial_gap_offset_m != c.initial_gap_offset_m
    assert a.impulse_time_s != c.impulse_time_s
    assert not np.array_equal(noise_a, noise_c)
    other_seed, _ = draw_conditions(dataclasses.replace(spec, seed=8), 4, 1)
    assert other_seed != a


def test_drawn_conditions_stay_in_their_ranges() -> None:
    spec = hata_spec()
    draws = [draw_conditions(spec, i, 1) for i in range(200)]
    scales = np.array([c.resistance_scale for c, _ in draws])
    offsets = np.array([c.initial_gap_offset_m[0] for c, _ in draws])
    delays = np.array([c.impulse_time_s - spec.impulse.at_s for c, _ in draws])
    assert np.all(np.abs(scales - 1.0) <= 0.05) and np.ptp(scales) > 0.08  # uniform +-5 %
    assert np.all(np.abs(offsets) <= 50e-6) and np.ptp(offsets) > 80e-6
    assert np.all((delays >= 0) & (delays < spec.dt_s))
    noise = np.concatenate([n[:, 0] for _, n in draws])
    assert noise.std() == pytest.approx(1e-6, rel=0.01)  # 120,200 samples of N(0, 1 um)


def test_switching_noise_off_keeps_the_other_draws() -> None:
    # Every quantity is always drawn, so switching one randomisation off changes no other.
    spec = hata_spec()
    silent = dataclasses.replace(spec.randomisation, sensor_noise_std_m=0.0)
    quiet = dataclasses.replace(spec, randomisation=silent)
    a, _ = draw_conditions(spec, 2, 1)
    b, noise = draw_conditions(quiet, 2, 1)
    assert dataclasses.replace(a, sensor_noise_std_m=0.0) == b and not noise.any()


def test_aligned_pulse_equals_the_impulse_protocol_and_jitter_keeps_the_area() -> None:
    impulse, dt = ImpulseSpec(0.5, pulse_s=0.002, at_s=0.1), 1e-3
    protocol = ImpulseProtocol(impulse=0.5, pulse_s=0.002, at_s=0.1, duration_s=0.6, target="actuators")
    reference = np.array([protocol.excitation(k * dt, dt).actuator_offset for k in range(600)])
    np.testing.assert_allclose(pulse_samples(impulse, 0.1, dt, 600), reference, rtol=1e-12, atol=0)
    shifted = pulse_samples(impulse, 0.1 + 0.3 * dt, dt, 600)
    assert shifted.sum() * dt == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_allclose(shifted[100:103], [0.7 * 250.0, 250.0, 0.3 * 250.0], rtol=1e-9)


@pytest.mark.parametrize(("model", "law", "impulse"), [("ball_hata", "lqr", 0.5), ("ball_inoue", "pd", 0.02)])
def test_quiet_trial_follows_the_reference_loop(model: str, law: str, impulse: float) -> None:
    # No randomisation: the compiled trial loop makes the calls of runner.run_loop, so its sensed gaps
    # equal run_loop's gap samples (same kernels, same order).
    spec = (hata_spec if model == "ball_hata" else inoue_spec)(randomisation=Randomisation())
    result = run_trial(spec, 0)
    plant = load_model(model)
    protocol = ImpulseProtocol(impulse=impulse, pulse_s=0.002, at_s=0.1, duration_s=spec.duration_s,
                               target="actuators")
    ref = run_loop(plant, design(plant, law, spec.rate_hz), rate_hz=spec.rate_hz, duration_s=spec.duration_s,
                   protocol=protocol)
    dev = np.abs(ref.gap_m[:, 0] - plant.equilibrium()[0][0])
    assert result.success and result.failure is None
    assert result.peak_deviation_m == pytest.approx(dev[100:].max(), rel=1e-12)
    outside = np.flatnonzero(dev > spec.band_m)
    assert result.settling_time_s == pytest.approx((outside[-1] + 1) * spec.dt_s - 0.1, abs=1e-12)


def test_randomised_trials_succeed_with_a_settling_time() -> None:
    results = [run_trial(inoue_spec(), i) for i in range(3)]
    assert all(r.success for r in results)
    times = [r.settling_time_s for r in results]
    assert all(0.1 < t < 1.0 for t in times) and len(set(times)) == 3  # conditions differ per trial


@pytest.mark.parametrize(("impulse", "reason"), [(-20.0, FailureReason.DROP), (20.0, FailureReason.CONTACT)])
def test_a_huge_impulse_reports_the_fault_not_an_exception(impulse: float, reason: FailureReason) -> None:
    # +-20 V s on the coil voltage (+-50 V saturated for 0.4 s worth of area): the ball falls or sticks.
    result = run_trial(hata_spec(impulse=ImpulseSpec(impulse, pulse_s=0.4, at_s=0.1), duration_s=0.8), 0)
    assert not result.success
    assert result.failure is reason
    assert result.settling_time_s is None
    assert 0.1 < result.fault_time_s < 0.8
    assert reason.value in result.message


def test_a_band_below_the_noise_is_not_settled() -> None:
    spec = hata_spec(band_m=0.5e-6)  # 1 um sensor noise keeps the ball moving by more than 0.5 um
    result = run_trial(spec, 1)
    assert result.failure is FailureReason.NOT_SETTLED and result.settling_time_s is None
    assert "not inside" in result.message


def test_bad_index_raises() -> None:
    with pytest.raises(TrialSpecError, match=r"^index:"):
        run_trial(hata_spec(), -1)


def test_settling_of_a_hand_built_two_channel_record() -> None:
    # Channel 1 leaves the 1 mm band last, at t = 0.3 s; the record is in band from 0.4 s to 1.0 s.
    t = np.arange(11) * 0.1
    gap = np.full((11, 2), 5e-3)
    gap[2, 0] = 5e-3 + 2e-3
    gap[3, 1] = 5e-3 - 3e-3
    s = settling(gap, np.array([5e-3, 5e-3]), 0.1, 0.1, 1e-3, 0.5)
    assert s.settled and s.settling_time_s == pytest.approx(0.3)  # 0.4 s - event at 0.1 s
    assert s.peak_deviation_m == pytest.approx(3e-3)
    assert s.final_rms_m == pytest.approx(0.0, abs=1e-18)
    assert t.shape == (11,)
    late = settling(gap, np.array([5e-3, 5e-3]), 0.1, 0.1, 1e-3, 0.7)  # in band for 0.6 s < 0.7 s
    assert not late.settled and late.settling_time_s is None


@pytest.mark.parametrize("bias", ["levitated", "design"])
def test_a_design_flown_on_another_plant(bias: str) -> None:
    # lqr designed for the 1.04 kg ball, flown on a 0.90 kg one (Hasegawa: 0.3 mm design, 0.18 mm plate)
    quiet = dataclasses.replace(hata_spec().randomisation, sensor_noise_std_m=0.0, initial_gap_offset_m=0.0,
                                impulse_jitter_samples=0.0, resistance_drift=0.0, resistance_field=None)
    spec = hata_spec(overrides={"mass_kg": 0.90}, design_overrides={"mass_kg": 1.04}, bias=bias,
                     randomisation=quiet, duration_s=1.0)
    assert TrialSpec.from_dict(spec.to_dict()) == spec
    result = run_trial(spec, 0)
    assert result.failure is not FailureReason.CONTACT and result.failure is not FailureReason.DROP
    light = load_model("ball_hata", overrides={"mass_kg": 0.90})
    designed = design(load_model("ball_hata"), "lqr", 1000.0)
    assert not np.allclose(designed.u_ref, light.linearize().u_eq)  # the lighter ball needs less voltage
    # re-centred on the lighter ball's bias voltage it levitates at 5 mm; with the design's bias it rises
    if bias == "levitated":
        assert result.success and result.final_rms_m < 5e-6
    else:  # steady levitation, but above the set point: a success only by the "steady" criterion
        assert not result.success and result.failure is FailureReason.NOT_SETTLED
        assert result.steady and result.final_offset_m > spec.band_m and "steady" in result.message
        steady = run_trial(dataclasses.replace(spec, success_criterion="steady"), 0)
        assert steady.success and steady.final_offset_m == result.final_offset_m


def test_design_overrides_name_the_bad_field() -> None:
    with pytest.raises(TrialSpecError, match=r"design_overrides\.no_such_field"):
        hata_spec(design_overrides={"no_such_field": 1.0})
    with pytest.raises(TrialSpecError, match="bias"):
        hata_spec(bias="guess")
