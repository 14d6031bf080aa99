"""The law registry, settings descriptors and the LinearController contract."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from maglev_control import (
    ControlLaw,
    ControllerDimensionError,
    LawRegistrationError,
    LawSettings,
    LinearController,
    PDSettings,
    SettingsError,
    UnknownLawError,
    design_controller,
    get_law,
    list_laws,
    register_law,
    registry,
    setting,
)


@pytest.fixture
def scratch_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))


@dataclasses.dataclass(frozen=True)
class _GainSettings(LawSettings):
    k: float = setting(2000.0, "gap gain", unit="{u}/m", min=0.0)


class _StaticGap(ControlLaw):
    """A new law is only a new class: du = k e_gap (a static P law; unstable for the ball)."""

    name = "static_gap"
    settings_type = _GainSettings

    def _design(self, plant, dt_s, settings):
        m = plant.n_inputs
        gain = np.hstack([settings.k * np.eye(m), np.zeros((m, m))])
        return LinearController(
            name=self.name, dt_s=dt_s, Ac=np.zeros((0, 0)), By=np.zeros((0, 2 * m)), Bu=np.zeros((0, m)),
            Cc=np.zeros((m, 0)), Dc=gain, Ad=np.zeros((0, 0)), Byd=np.zeros((0, 2 * m)), Bud=np.zeros((0, m)),
            Cd=np.zeros((m, 0)), Dd=gain, y_ref=plant.y_eq, u_ref=plant.u_eq,
            command_min=plant.command_min, command_max=plant.command_max,
        )


def test_builtin_laws_and_unknown_name() -> None:
    assert list_laws() == ["hinf", "lqr", "mu", "open_loop", "pd"]
    with pytest.raises(UnknownLawError,
                       match="unknown control law 'pid'; known laws: hinf, lqr, mu, open_loop, pd") as info:
        get_law("pid")
    assert isinstance(info.value, KeyError) and info.value.known == ["hinf", "lqr", "mu", "open_loop", "pd"]


def test_a_new_law_is_a_new_class(scratch_registry, inoue_plant) -> None:
    register_law(_StaticGap)
    assert "static_gap" in list_laws()
    ctrl = get_law("static_gap").design(inoue_plant, 1e-3)
    assert ctrl.n_states == 0 and ctrl.Dd[0, 0] == 2000.0
    # and it goes through the same acceptance path (a P law without damping is rejected)
    from maglev_control import ControllerRejected

    with pytest.raises(ControllerRejected, match="UNSTABLE"):
        design_controller(inoue_plant, "static_gap", 1e-3)


def test_registration_is_checked(scratch_registry) -> None:
    with pytest.raises(LawRegistrationError, match="not a ControlLaw subclass"):
        register_law(int)
    register_law(_StaticGap)
    clash = type("Clash", (_StaticGap,), {})
    with pytest.raises(LawRegistrationError, match="'static_gap' is already registered"):
        register_law(clash)
    abstract = type("Abstract", (ControlLaw,), {"name": "abstract", "settings_type": _GainSettings})
    with pytest.raises(LawRegistrationError, match="does not implement"):
        register_law(abstract)


def test_describe_settings_gives_descriptor_material(inoue_plant) -> None:
    specs = {s.name: s for s in get_law("pd").describe_settings(inoue_plant)}
    assert list(specs) == ["kp", "kd", "kc", "derivative_filter_s", "discretization"]
    assert specs["kp"].unit == "A/m" and specs["kp"].default == 1368.0 and specs["kp"].min == 0.0
    assert specs["kd"].unit == "A s/m" and specs["kd"].max is None
    assert specs["discretization"].choices == ("hold_compensated", "backward", "tustin", "zoh")
    assert get_law("pd").describe_settings()[0].unit == "A or V/m"


def test_settings_validate_type_range_and_names() -> None:
    assert PDSettings(kp=1000).kp == 1000.0 and isinstance(PDSettings(kp=1000).kp, float)
    with pytest.raises(SettingsError, match="kp: expected a number, got True"):
        PDSettings(kp=True)
    with pytest.raises(SettingsError, match=r"derivative_filter_s: 2\.0 is above its maximum 1\.0 s"):
        PDSettings(derivative_filter_s=2.0)
    with pytest.raises(SettingsError, match="kq: unknown setting") as info:
        PDSettings().updated({"kq": 1.0})
    assert info.value.field == "kq"
    with pytest.raises(dataclasses.FrozenInstanceError):
        PDSettings().kp = 1.0  # type: ignore[misc]


def test_design_checks_its_inputs(inoue_plant) -> None:
    from maglev_control import LQRSettings

    with pytest.raises(ValueError, match="dt_s must be a positive"):
        get_law("pd").design(inoue_plant, 0.0)
    with pytest.raises(SettingsError, match="law 'pd' needs PDSettings, got LQRSettings"):
        get_law("pd").design(inoue_plant, 1e-3, LQRSettings())


def _pd(inoue_plant):
    return get_law("pd").design(inoue_plant, 1e-3)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"Byd": np.zeros((2, 3))}, r"Byd: has shape \(2, 3\), expected \(2, 2\)"),
        ({"Dc": np.array([[np.nan, 0.0]])}, "Dc: has non-finite entries"),
        ({"Cd": np.zeros((2, 2))}, r"Cd: has shape \(2, 2\), expected \(1, 2\)"),
        ({"dt_s": -1e-3}, "dt_s: must be a positive"),
        ({"command_max": np.array([1.0])}, "do not contain u_ref"),
        ({"command_min": np.array([np.nan])}, "command_min: has NaN entries"),
        ({"state_kind": "plant_estimate"}, "x_ref: is required"),
        ({"state_kind": "estimate"}, "state_kind: must be one of"),
    ],
)
def test_linear_controller_names_the_bad_matrix(inoue_plant, change, match) -> None:
    with pytest.raises(ControllerDimensionError, match=match):
        dataclasses.replace(_pd(inoue_plant), **change)


def test_linear_controller_is_immutable(inoue_plant) -> None:
    ctrl = _pd(inoue_plant)
    with pytest.raises(ValueError, match="read-only"):
        ctrl.Ad[0, 0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctrl.name = "x"  # type: ignore[misc]


def test_errors_survive_pickling() -> None:
    # A trial's error crosses from a worker process (a pool that cannot unpickle it breaks).
    import pickle

    from maglev_control.errors import ControllerDimensionError, ControllerRejected, SettingsError, UnknownLawError

    for exc in (SettingsError("kp", "must be finite"), UnknownLawError("x", ["pd"]),
                ControllerDimensionError("A", "not square"), ControllerRejected("no", field="kp")):
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc) and str(back) == str(exc) and vars(back) == vars(exc)
