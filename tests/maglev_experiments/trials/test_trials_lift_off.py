"""Lift-off trials (``TrialSpec.start = "rest"``, Hasegawa 6.3): the body starts on its supports, the
law lifts it, the impulse follows; the supports' gap is drawn per trial."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from trial_fixtures import hata_spec

from maglev_experiments.simulation.trials import (
    FailureReason,
    ImpulseSpec,
    Randomisation,
    TrialSpec,
    TrialSpecError,
    draw_conditions,
    run_trial,
    summarise,
)

LIFT_RANDOM = Randomisation(sensor_noise_std_m=1e-6, impulse_jitter_samples=1.0, rest_gap_jitter_m=0.1e-3)


def plate_lift_spec(**changes: object) -> TrialSpec:
    """The 0.3 mm plate + LQR (Q = I, R = I) lifted from supports at 10 mm, a 0.05 V s impulse at 1.5 s."""
    values: dict[str, object] = dict(
        model="plate_hasegawa", law="lqr", rate_hz=1000.0, duration_s=2.5,
        impulse=ImpulseSpec(-0.05, pulse_s=0.005, at_s=1.5), band_m=1e-4, hold_s=0.3,
        overrides={"drop_gap_m": 10e-3}, law_settings={"q_gap": 1.0, "q_velocity": 1.0, "q_current": 1.0, "r": 1.0},
        randomisation=LIFT_RANDOM, seed=2, start="rest")
    values.update(changes)
    return TrialSpec(**values)  # type: ignore[arg-type]


def test_a_lift_off_trial_lifts_the_plate_from_its_supports_then_takes_the_impulse() -> None:
    spec = plate_lift_spec()
    results = [run_trial(spec, i) for i in range(3)]
    for r in results:
        assert r.success, r.message
        # it lay on its supports (10 mm +- 0.1 mm), came up to 5 mm well before the impulse, and the
        # settling counts from the impulse
        assert r.conditions.rest_gap_m == pytest.approx(10e-3, abs=0.1e-3)
        assert r.levitated_s is not None and 0.05 < r.levitated_s < spec.impulse.at_s
        assert r.settling_time_s is not None and r.settling_time_s < spec.duration_s - spec.impulse.at_s
    gaps = [r.conditions.rest_gap_m for r in results]
    assert len(set(gaps)) == 3  # drawn per trial
    summary = summarise(results)
    assert summary.n_levitated == 3 and summary.levitated_median_s is not None


def test_supports_out_of_the_magnets_reach_leave_the_plate_lying_there() -> None:
    # at 20 mm the +-30 V amplifier's most current (1.46 A) pulls 4.8 N against 10.6 N of weight
    r = run_trial(plate_lift_spec(overrides={"drop_gap_m": 20e-3}), 0)
    assert not r.success and r.failure is FailureReason.NOT_SETTLED
    assert r.levitated_s is None and "never reached the set point" in r.message
    assert r.peak_deviation_m == pytest.approx(5e-3, abs=0.2e-3)  # lay at 10 mm (sensor end) all along


def test_a_ball_is_lifted_off_its_catcher_and_settles_as_when_it_started_levitated() -> None:
    randomisation = dataclasses.replace(hata_spec().randomisation, initial_gap_offset_m=0.0)
    impulse = ImpulseSpec(0.5, pulse_s=0.002, at_s=0.5)
    lifted = run_trial(hata_spec(start="rest", overrides={"drop_gap_m": 7e-3}, randomisation=randomisation,
                                 duration_s=1.0, impulse=impulse), 0)
    levitated = run_trial(hata_spec(randomisation=randomisation, duration_s=1.0, impulse=impulse), 0)
    assert lifted.conditions.rest_gap_m == 7e-3
    assert lifted.success and lifted.levitated_s is not None and 0.02 < lifted.levitated_s < 0.5
    # the lift is over long before the impulse: the same settling as from the set point
    assert lifted.settling_time_s == pytest.approx(levitated.settling_time_s, abs=2e-3)
    # ball_hata's shipped catcher (12 mm, 7 mm below the set point) is out of its LQR's reach
    far = run_trial(hata_spec(start="rest", randomisation=randomisation, duration_s=1.0, impulse=impulse), 0)
    assert far.failure is FailureReason.NOT_SETTLED and far.levitated_s is None


def test_the_supports_draw_comes_last_so_set_point_trials_keep_their_conditions() -> None:
    spec = hata_spec()
    before, noise = draw_conditions(spec, 3, 1)
    assert before.rest_gap_m is None
    rest = hata_spec(start="rest", randomisation=dataclasses.replace(
        spec.randomisation, initial_gap_offset_m=0.0, rest_gap_jitter_m=1e-4))
    lifted, noise_rest = draw_conditions(rest, 3, 1, rest_gap_m=10e-3)
    assert lifted.resistance_scale == before.resistance_scale
    assert lifted.impulse_time_s == before.impulse_time_s and np.array_equal(noise, noise_rest)
    assert lifted.rest_gap_m is not None and abs(lifted.rest_gap_m - 10e-3) <= 1e-4


@pytest.mark.parametrize(("changes", "field"), [
    ({"start": "floor"}, "start"),
    ({"start": "rest"}, "randomisation.initial_gap_offset_m"),  # hata's randomisation has offsets
    ({"randomisation": Randomisation(rest_gap_jitter_m=1e-4)}, "randomisation.rest_gap_jitter_m"),
])
def test_a_bad_start_is_refused_naming_the_field(changes: dict[str, object], field: str) -> None:
    with pytest.raises(TrialSpecError) as info:
        hata_spec(**changes)
    assert info.value.field == field


def test_a_negative_supports_jitter_is_refused() -> None:
    with pytest.raises(TrialSpecError, match=r"randomisation\.rest_gap_jitter_m"):
        Randomisation(rest_gap_jitter_m=-1e-4)


def test_a_lift_off_spec_survives_json() -> None:
    spec = plate_lift_spec()
    assert TrialSpec.from_dict(spec.to_dict()) == spec


def _coils_off(model):
    """A law that commands nothing (zero current), whatever it measures."""
    import numpy as np

    from maglev_control.controller import LinearController

    lin = model.linearize()
    empty = np.zeros((0, 0))
    return LinearController(
        name="off", dt_s=1e-3, Ac=empty, By=np.zeros((0, 2)), Bu=np.zeros((0, 1)), Cc=np.zeros((1, 0)),
        Dc=np.zeros((1, 2)), Ad=empty, Byd=np.zeros((0, 2)), Bud=np.zeros((0, 1)), Cd=np.zeros((1, 0)),
        Dd=np.zeros((1, 2)), y_ref=lin.y_eq, u_ref=np.zeros(1), command_min=np.zeros(1),
        command_max=lin.command_max)


def test_a_drop_before_the_lift_off_ends_is_no_fault_after_it_one_is() -> None:
    from maglev_experiments.simulation.trials.noisy_loop import run_noisy_loop
    from maglev_plant.models import load_model
    from maglev_plant.models.kernels import EVENT_DROP

    ball = load_model("ball_inoue")
    x0 = ball.displaced_state(ball.rest_state(), -0.2e-3)  # 0.2 mm above the catcher, coils off: it falls back
    n = 400
    zero = np.zeros(n)
    noise = np.zeros((n + 1, 1))
    strict = run_noisy_loop(ball, _coils_off(ball), x0, 1e-3, zero, zero, noise)
    assert strict.event_code == EVENT_DROP
    landed = strict.gap_m.shape[0] - 1  # the sample it reached the catcher
    assert 5 < landed < n
    lenient = run_noisy_loop(ball, _coils_off(ball), x0, 1e-3, zero, zero, noise, drop_free_until=landed)
    assert lenient.event_code == 0 and lenient.gap_m.shape[0] == n + 1  # still lifting off: ran to the end
    np.testing.assert_allclose(lenient.gap_m[-1], ball.params.drop_gap_m, atol=1e-9)  # lying on it
    late = run_noisy_loop(ball, _coils_off(ball), x0, 1e-3, zero, zero, noise, drop_free_until=landed - 1)
    assert late.event_code == EVENT_DROP and late.gap_m.shape[0] == landed + 1  # the lift-off was over
