"""Contact with the magnet, drop onto the catcher, recovery; never NaN, also for absurd inputs."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant import PlantEvent, load_model


def _run(model, x, command, n_samples, dt_s, force_n=0.0):
    """Hold ``command`` (through the actuator) for ``n_samples``; return states and events."""
    applied, _ = model.actuate(command)
    states, events = [], []
    for _ in range(n_samples):
        result = model.step(x, applied, force_n, dt_s)
        x = result.x
        assert np.all(np.isfinite(x))
        states.append(x)
        events.append((result.event, result.detail))
    return np.array(states), events


def _kinds(events):
    return [kind for kind, _ in events if kind is not PlantEvent.NONE]


def test_inoue_contact_drop_and_recovery():
    model = load_model("ball_inoue")
    x_eq, _ = model.equilibrium()
    contact, drop = model.params.contact_gap_m, model.params.drop_gap_m
    # full current: pulled to the magnet face and held there
    states, events = _run(model, x_eq, [10.0], 300, 1e-3)
    assert _kinds(events) == [PlantEvent.CONTACT]
    assert "held at the magnet" in next(d for k, d in events if k is PlantEvent.CONTACT)
    assert states[-1][0] == contact and states[-1][1] == 0.0
    assert np.all(states[:, 0] >= contact)
    # no current: released (RECOVERED), falls onto the catcher (DROP) and rests there
    states, events = _run(model, states[-1], [0.0], 500, 1e-3)
    assert _kinds(events) == [PlantEvent.RECOVERED, PlantEvent.DROP]
    assert "left the magnet" in next(d for k, d in events if k is PlantEvent.RECOVERED)
    assert states[-1][0] == drop and states[-1][1] == 0.0
    assert np.all(states[:, 0] <= drop)
    # full current again: lifted off the catcher (the force law is finite there: 39 N > m g)
    states, events = _run(model, states[-1], [10.0], 300, 1e-3)
    assert _kinds(events) == [PlantEvent.RECOVERED, PlantEvent.CONTACT]
    assert "left the catcher" in next(d for k, d in events if k is PlantEvent.RECOVERED)


def test_body_leaves_the_magnet_only_when_pushed_away():
    model = load_model("ball_inoue")
    held = np.array([0.0, 0.0, 3.0])  # at the face: 3 A pull (~120 N) exceeds m g + 10 N
    result = model.step(held, [3.0], 10.0, 1e-3)
    assert result.event is PlantEvent.NONE and result.x[0] == 0.0
    result = model.step(held, [3.0], 200.0, 1e-3)  # the voice coil pushes harder than the magnet pulls
    assert result.event is PlantEvent.RECOVERED and result.x[0] > 0.0 and result.x[1] > 0.0


@pytest.mark.parametrize("coil_model", ["A", "B", "eddy"])
def test_hata_amplifier_current_limit_and_stops(coil_model):
    # +50 V would drive 2 A through 24.8 ohm: a 1.5 A limit (instead of 4 A, Table A.1) is reached
    model = load_model("ball_hata", overrides={"coil_model": coil_model, "current_max_a": 1.5})
    x_eq, _ = model.equilibrium()
    states, events = _run(model, x_eq, [1e6], 3000, 1e-4)  # absurd command: +50 V
    currents = states @ model.current_matrix.T
    assert 1.5 - 1e-3 < np.max(currents) <= 1.5 + 1e-6
    assert _kinds(events) == [PlantEvent.CONTACT]
    assert states[-1][0] == model.params.contact_gap_m
    states, events = _run(model, states[-1], [-np.inf], 5000, 1e-4)  # -50 V
    currents = states @ model.current_matrix.T
    assert np.min(currents) >= -1e-6  # unipolar amplifier
    assert _kinds(events) == [PlantEvent.RECOVERED, PlantEvent.DROP]
    assert states[-1][0] == model.params.drop_gap_m


@pytest.mark.parametrize("name", ["ball_inoue", "ball_hata"])
def test_kernel_step_never_returns_nan(name):
    model = load_model(name)
    kern = model.kernels()
    x, _ = model.equilibrium()
    rng = np.random.default_rng(3)
    lo, hi = kern.params[4], kern.params[5]  # P_CONTACT, P_DROP
    inputs = [np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0]
    for _ in range(400):
        applied = np.array([rng.choice(inputs)])
        force = float(rng.choice(inputs))
        x, code = kern.step(x, applied, force, 1e-3, kern.params)
        assert np.all(np.isfinite(x))
        assert lo <= x[0] <= hi
        assert code in (0, 1, 2, 3)


def test_event_codes_are_the_enum():
    from maglev_plant.models import kernels as kn

    kernel_codes = (kn.EVENT_NONE, kn.EVENT_CONTACT, kn.EVENT_DROP, kn.EVENT_RECOVERED)
    assert [e.value for e in PlantEvent] == [0, 1, 2, 3, 4, 5] and kernel_codes == (0, 1, 2, 3)
    # the first four are the kernels' codes; the last two only the simulator reports, with a fixture
    assert [e.name for e in PlantEvent] == ["NONE", "CONTACT", "DROP", "RECOVERED", "FIXTURE_HELD",
                                            "FIXTURE_RELEASED"]
