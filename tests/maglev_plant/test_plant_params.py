"""Parameter files: loading, overrides, validation errors that name the field."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from maglev_plant import (
    ParameterError,
    UnknownModelError,
    list_models,
    list_parameter_sets,
    load_model,
    load_parameter_set,
)
from maglev_plant.models import HataParameters, InoueParameters
from maglev_plant.models import kernels as kn
from maglev_plant.models.parameter_sets import PARAMETER_DIR


def _write(tmp_path: Path, content: dict, name: str = "user.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(content), encoding="utf-8")
    return path


def _shipped(set_name: str) -> dict:
    return yaml.safe_load((PARAMETER_DIR / f"{set_name}.yaml").read_text(encoding="utf-8"))


def test_registry_lists_models_and_sets():
    assert list_models() == ["ball_hata", "ball_inoue", "plate_hasegawa"]
    assert list_parameter_sets("ball_inoue") == ["inoue2004_experiment", "inoue2004_theory"]
    assert list_parameter_sets("ball_hata") == ["hata1998"]
    with pytest.raises(UnknownModelError, match="no plant model 'ball_nope'"):
        list_parameter_sets("ball_nope")
    with pytest.raises(UnknownModelError, match="no shipped parameter set 'nope'"):
        load_parameter_set("ball_inoue", "nope")


@pytest.mark.parametrize("set_name", ["inoue2004_theory", "inoue2004_experiment", "hata1998"])
def test_shipped_sets_are_complete_and_documented(set_name):
    content = _shipped(set_name)
    assert content["name"] == set_name
    assert len(content["notes"]) > 200  # every choice the paper does not make is explained
    params = load_parameter_set(content["model"], set_name)
    assert dataclasses.is_dataclass(params)
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.mass_kg = 1.0


def test_printed_values_of_the_shipped_sets():
    theory = load_parameter_set("ball_inoue", "inoue2004_theory")  # Inoue eq. (10)
    assert (theory.mass_kg, theory.current_lag_s) == (0.615, 0.011)
    assert theory.force_constant_n_m2_a2 == pytest.approx(62.817e-6)
    assert theory.gap_offset_m == pytest.approx(2.148e-3)
    experiment = load_parameter_set("ball_inoue", "inoue2004_experiment")  # Inoue eq. (11)-(13)
    assert experiment.mass_kg == 0.632
    assert experiment.force_constant_n_m2_a2 == pytest.approx(73.241e-6)
    assert experiment.gap_offset_m == pytest.approx(0.822e-3)
    hata = load_parameter_set("ball_hata", "hata1998")  # Hata Tables 5.1.1, 5.1.5, A.1-A.3
    assert (hata.mass_kg, hata.resistance_ohm, hata.inductance_h) == (1.04, 24.8, 0.859)
    assert (hata.adc_bits, hata.dac_bits, hata.command_max_v, hata.current_max_a) == (16, 12, 50.0, 4.0)
    assert hata.gap_offset_m == pytest.approx(-1.76e-3)


@pytest.mark.parametrize(
    ("overrides", "field", "match"),
    [
        ({"mass_kg": -0.6}, "mass_kg", "must be > 0 kg"),
        ({"mass_kg": math.nan}, "mass_kg", "must be finite"),
        ({"current_lag_s": "slow"}, "current_lag_s", "must be a number"),
        ({"adc_bits": 1.5}, "adc_bits", "integer"),
        ({"contact_gap_m": 6e-3}, "setpoint_gap_m", "contact_gap_m"),
        ({"command_max_a": 1.0}, "command_max_a", "equilibrium current"),
        ({"sensor_max_m": -1.0}, "sensor_max_m", "sensor_min_m"),
        ({"mass_kgg": 0.6}, "mass_kgg", "unknown parameter"),
    ],
)
def test_invalid_overrides_name_the_field(overrides, field, match):
    with pytest.raises(ParameterError, match=match) as info:
        load_parameter_set("ball_inoue", "inoue2004_theory", overrides)
    assert info.value.field == field
    assert info.value.source.endswith("overrides")  # the override itself, or the file combined with it


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"coil_model": "C"}, "coil_model"),
        ({"contact_gap_m": 1.0e-3}, "contact_gap_m"),  # 1.0 mm + x0 (-1.76 mm) < 0: singular force law
        ({"current_max_a": 0.5}, "current_max_a"),  # below I0 = 0.79 A
        ({"resistance_ohm": 0.0}, "resistance_ohm"),
    ],
)
def test_invalid_hata_parameters(overrides, field):
    with pytest.raises(ParameterError) as info:
        load_parameter_set("ball_hata", "hata1998", overrides)
    assert info.value.field == field


def test_user_file_from_tmp_path(tmp_path):
    content = _shipped("inoue2004_theory")
    content["name"] = "my_rig"
    content["parameters"]["mass_kg"] = 0.7
    path = _write(tmp_path, content, "my_rig.yaml")
    for ref in (path, str(path)):
        model = load_model("ball_inoue", ref, {"current_lag_s": 0.008})
        assert model.params.mass_kg == 0.7
        assert model.params.current_lag_s == 0.008
        assert model.source == str(path)
        # I0 = (X0 + delta) sqrt(m g / km), Inoue eq. (3), with the user's mass
        assert model.equilibrium()[1][0] == pytest.approx(7.398e-3 * math.sqrt(0.7 * 9.8 / 62.817e-6))


@pytest.mark.parametrize(
    ("edit", "field", "match"),
    [
        (lambda c: c["parameters"].pop("current_lag_s"), "current_lag_s", "missing parameter"),
        (lambda c: c["parameters"].update(mass_kgg=0.6), "mass_kgg", "unknown parameter"),
        (lambda c: c["parameters"].update(mass_kg=float("nan")), "mass_kg", "finite"),
        (lambda c: c["parameters"].update(mass_kg=-1.0), "mass_kg", "> 0"),
        (lambda c: c.update(parameter=c.pop("parameters")), "parameter", "unknown top-level key"),
        (lambda c: c.pop("source"), "source", "missing top-level key"),
        (lambda c: c.update(model="ball_hata"), "model", "file is for model 'ball_hata'"),
    ],
)
def test_bad_user_file_names_field_and_file(tmp_path, edit, field, match):
    content = _shipped("inoue2004_theory")
    edit(content)
    path = _write(tmp_path, content)
    with pytest.raises(ParameterError, match=match) as info:
        load_parameter_set("ball_inoue", path)
    assert info.value.field == field
    assert info.value.source == str(path)
    assert str(path) in str(info.value)


def test_unreadable_and_non_mapping_files(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_parameter_set("ball_inoue", tmp_path / "absent.yaml")
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="must be a YAML mapping"):
        load_parameter_set("ball_inoue", path)


def test_load_model_from_dataclass_with_overrides():
    base = load_parameter_set("ball_hata", "hata1998")
    model = load_model("ball_hata", base, {"coil_model": "B"})
    assert model.params.coil_model == "B"
    assert model.source == "<direct>"
    with pytest.raises(ParameterError, match="unknown parameter") as info:
        load_model("ball_hata", base, {"coli_model": "B"})
    assert info.value.field == "coli_model"


@pytest.mark.parametrize("params_type", [InoueParameters, HataParameters])
def test_flat_layout_header(params_type):
    set_name = "inoue2004_theory" if params_type is InoueParameters else "hata1998"
    model_name = "ball_inoue" if params_type is InoueParameters else "ball_hata"
    params = load_parameter_set(model_name, set_name)
    flat = params.to_array()
    assert flat.dtype == np.float64
    assert flat.size == kn.N_COMMON + len(params._SPECIFIC_FIELDS)
    expected = {
        kn.P_GRAVITY: params.gravity_m_s2,
        kn.P_MASS: params.mass_kg,
        kn.P_FORCE_K: params.force_constant_n_m2_a2,
        kn.P_GAP_OFFSET: params.gap_offset_m,
        kn.P_CONTACT: params.contact_gap_m,
        kn.P_DROP: params.drop_gap_m,
        kn.P_SENSOR_MIN: params.sensor_min_m,
        kn.P_SENSOR_MAX: params.sensor_max_m,
        kn.P_ADC_BITS: params.adc_bits,
        kn.P_ADC_SPAN: params.adc_span_m,
        kn.P_DAC_BITS: params.dac_bits,
        kn.P_MAX_SUBSTEP: params.max_substep_s,
        kn.P_CMD_MIN: getattr(params, params._COMMAND_FIELDS[0]),
        kn.P_CMD_MAX: getattr(params, params._COMMAND_FIELDS[1]),
        kn.P_DAC_SPAN: getattr(params, params._COMMAND_FIELDS[2]),
    }
    for index, value in expected.items():
        assert flat[index] == value, index
