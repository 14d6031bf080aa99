"""``PlantModel.rest_state``: the body on its catcher with the coils off stays there (a lift-off's start)."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_plant.models import load_model
from maglev_plant.models.base import PlantEvent

CASES = [("ball_inoue", {}), ("ball_hata", {}), ("plate_hasegawa", {}),
         ("plate_hasegawa", {"thickness_m": 0.18e-3}), ("plate_hasegawa", {"drop_gap_m": 8e-3})]


@pytest.mark.parametrize(("name", "overrides"), CASES)
def test_the_rest_state_lies_on_the_catcher_and_stays_there(name: str, overrides: dict[str, float]) -> None:
    model = load_model(name, overrides=overrides)
    drop_m = model.params.drop_gap_m
    x = model.rest_state()
    kinds = np.asarray(model.state_kinds)
    assert np.all(x[kinds != "position"] == 0.0)  # no motion, no current
    np.testing.assert_allclose(model.gaps_m(x), drop_m, rtol=0, atol=1e-12)
    if name.startswith("plate"):  # a flat plate on supports under all ten magnets
        np.testing.assert_allclose(model.magnet_gaps_m(x), drop_m, rtol=0, atol=1e-12)
    # 0.5 s with the coils off: gravity holds it on the catcher, nothing moves, no event
    y = x
    for _ in range(500):
        step = model.step(y, np.zeros(model.n_inputs), 0.0, 1e-3)
        assert step.event is PlantEvent.NONE
        y = step.x
    # (a plate's ten supports are held by the stops' iterative projection, which leaves a rate of about
    # a tenth of one substep's gravity increment (1e-3 m/s) each substep: the plate chatters in place by
    # 14 nm over the 0.5 s, a twentieth of an ADC count; a ball is held exactly)
    np.testing.assert_allclose(model.gaps_m(y), drop_m, rtol=0, atol=1e-7)
    assert np.max(np.abs(y[kinds == "velocity"])) < 2e-4


def test_full_voltage_lifts_the_plate_off_its_supports() -> None:
    """What a lift-off needs of the model: the coils' pull lifts the plate and the step says so."""
    model = load_model("plate_hasegawa", overrides={"drop_gap_m": 8e-3})
    x = model.rest_state()
    events = []
    for _ in range(300):
        step = model.step(x, np.full(5, model.params.command_max_v), 0.0, 1e-3)
        events.append(step.event)
        x = step.x
    assert PlantEvent.RECOVERED in events
    assert np.all(model.magnet_gaps_m(x) < 8e-3 - 1e-4)
