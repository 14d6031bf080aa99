"""Controller files: round trip, and rejection of malformed / wrong / non-finite / unstable files."""

from __future__ import annotations

import json

import control as ct
import numpy as np
import pytest

from maglev_control.robust import (
    ControllerFileError,
    bumpless_state,
    load_controller_file,
    save_controller_file,
)

PLANT = ct.ss([[0.0, 1.0], [4.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])  # unstable, pole at +2
# u = K y with K = -(6 s + 20) / (s / 100 + 1): s^2 - 4 + (6 s + 20) ~ (s + 2)(s + 4) at low frequency
K_GOOD = ct.ss(ct.tf([-600.0, -2000.0], [1.0, 100.0]))


def _write(tmp_path, **overrides):
    meta = {
        "format": "maglev-controller",
        "format_version": 1,
        "kind": "mu",
        "input_names": ["gap_error_m"],
        "output_names": ["coil_voltage_dev_v"],
        "operating_point": {"gap_m": 0.005},
    }
    arrays = {
        "A": K_GOOD.A,
        "B": K_GOOD.B,
        "C": K_GOOD.C,
        "D": K_GOOD.D,
        "plant_A": PLANT.A,
        "plant_B": PLANT.B,
        "plant_C": PLANT.C,
        "plant_D": PLANT.D,
        "metadata": np.array(json.dumps(meta)),
    }
    for key, val in overrides.items():
        if key.startswith("meta_"):
            meta[key[5:]] = val
            arrays["metadata"] = np.array(json.dumps(meta))
        elif val is None:
            arrays.pop(key)
        else:
            arrays[key] = val
    path = tmp_path / "k.npz"
    np.savez(path, **arrays)
    return path


def test_round_trip_keeps_matrices_and_metadata(tmp_path):
    path = save_controller_file(
        tmp_path / "k.npz",
        K_GOOD,
        PLANT,
        kind="hinf",
        input_names=("gap_error_m",),
        output_names=("coil_voltage_dev_v",),
        operating_point={"gap_m": 0.005},
        design={"peak": np.float64(0.8), "history": [1.2, 0.8]},
    )
    cf = load_controller_file(path)
    np.testing.assert_array_equal(cf.a, K_GOOD.A)
    assert cf.kind == "hinf" and cf.order == 1 and cf.design["history"] == [1.2, 0.8]
    assert np.max(cf.closed_loop_poles().real) < 0


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"A": None}, "^A in .*: is missing"),
        ({"B": np.ones((2, 1))}, r"^B in .*: has shape \(2, 1\), expected \(1, 1\)"),
        ({"plant_C": np.ones((2, 2))}, "^plant_C in "),
        ({"A": np.array([[np.nan]])}, "^A in .*: has non-finite entries"),
        ({"meta_kind": "pid"}, "metadata.kind"),
        ({"meta_format_version": 7}, "metadata.format_version"),
        ({"meta_input_names": ["a", "b"]}, "metadata.input_names"),
        ({"meta_operating_point": {"gap_m": "five"}}, "metadata.operating_point.gap_m"),
    ],
)
def test_malformed_files_are_rejected_naming_the_field(tmp_path, overrides, field):
    with pytest.raises(ControllerFileError, match=field):
        load_controller_file(_write(tmp_path, **overrides))


def test_a_controller_that_does_not_stabilise_is_rejected(tmp_path):
    path = _write(tmp_path, D=np.array([[1.0]]), C=np.array([[0.0]]))  # positive gap feedback
    with pytest.raises(ControllerFileError, match=r"^stability in .*: the controller does not stabilise"):
        load_controller_file(path)


def test_not_an_npz_and_missing_file(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_text("not a zip")
    with pytest.raises(ControllerFileError, match=r"^file in .*: is not a readable \.npz file"):
        load_controller_file(bad)
    with pytest.raises(ControllerFileError, match="does not exist"):
        load_controller_file(tmp_path / "none.npz")


def test_bumpless_state_reproduces_the_running_command(tmp_path):
    cf = load_controller_file(_write(tmp_path))
    ad, bd, cd, dd = cf.discretize(1e-4)
    y, u = np.array([1e-4]), np.array([0.7])
    x = bumpless_state(ad, bd, cd, dd, y, u)
    np.testing.assert_allclose(cd @ x + dd @ y, u, rtol=1e-10)
