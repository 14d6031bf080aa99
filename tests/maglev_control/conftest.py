"""Linearised ball plants built from the papers' closed forms.

Stand-ins for ``maglev_plant.models.load_model(...).linearize()`` until the plant models exist
(the lead will switch these fixtures). Command limits are fixture choices, not paper values
except Hata's amplifier (+-50 V, Hata Table A.1).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from maglev_plant.linear import LinearModel

# Inoue et al. 2004, eq. (10), SI
INOUE_MASS_KG = 0.615
INOUE_KM_N_M2_PER_A2 = 62.817e-6
INOUE_DELTA_M = 2.148e-3
INOUE_GAP_M = 5.25e-3
GRAVITY_M_S2 = 9.8
INOUE_ALPHA_S = 0.011

# Hata 1998, model A (eq. 4.8), Tables 5.1.1 / 5.1.5
HATA_MASS_KG = 1.04
HATA_KX_N_PER_M = 6.27e3
HATA_KI_N_PER_A = 25.7
HATA_L0_H = 0.859
HATA_R0_OHM = 24.8
HATA_GAP_M = 5.00e-3
HATA_CURRENT_A = 0.789


def inoue_linear(alpha_s: float = INOUE_ALPHA_S, command_max_a: float = 5.0) -> LinearModel:
    """Inoue eq. (5)-(7) linearised at X0 with the current lag (6); command = current command, A."""
    m, km, dl, x0 = INOUE_MASS_KG, INOUE_KM_N_M2_PER_A2, INOUE_DELTA_M, INOUE_GAP_M
    i0 = math.sqrt(m * GRAVITY_M_S2 * (x0 + dl) ** 2 / km)  # eq. (3): 2.2915 A
    kx = 2.0 * km * i0**2 / (x0 + dl) ** 3
    ki = 2.0 * km * i0 / (x0 + dl) ** 2
    return LinearModel(
        A=[[0.0, 1.0, 0.0], [kx / m, 0.0, -ki / m], [0.0, 0.0, -1.0 / alpha_s]],
        B=[[0.0], [0.0], [1.0 / alpha_s]],
        C=[[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        D=np.zeros((2, 1)),
        E=[[0.0], [1.0 / m], [0.0]],
        x_eq=[x0, 0.0, i0],
        u_eq=[i0],
        y_eq=[x0, i0],
        state_names=("gap_m", "velocity_m_s", "current_a"),
        input_names=("current_command_a",),
        output_names=("gap_m", "current_a"),
        disturbance_names=("force_n",),
        command_mode="current",
        state_kinds=("position", "velocity", "current"),
        output_kinds=("position", "current"),
        command_min=np.array([0.0]),
        command_max=np.array([command_max_a]),
    )


def hata_linear() -> LinearModel:
    """Hata model A, eq. (4.8); command = coil voltage, V."""
    M, kx, ki, L, R = HATA_MASS_KG, HATA_KX_N_PER_M, HATA_KI_N_PER_A, HATA_L0_H, HATA_R0_OHM
    return LinearModel(
        A=[[0.0, 1.0, 0.0], [kx / M, 0.0, -ki / M], [0.0, 0.0, -R / L]],
        B=[[0.0], [0.0], [1.0 / L]],
        C=[[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        D=np.zeros((2, 1)),
        E=[[0.0], [1.0 / M], [0.0]],
        x_eq=[HATA_GAP_M, 0.0, HATA_CURRENT_A],
        u_eq=[R * HATA_CURRENT_A],
        y_eq=[HATA_GAP_M, HATA_CURRENT_A],
        state_names=("gap_m", "velocity_m_s", "current_a"),
        input_names=("coil_voltage_v",),
        output_names=("gap_m", "current_a"),
        disturbance_names=("force_n",),
        command_mode="voltage",
        state_kinds=("position", "velocity", "current"),
        output_kinds=("position", "current"),
        command_min=np.array([-50.0]),
        command_max=np.array([50.0]),
    )


@pytest.fixture
def make_inoue() -> Callable[..., LinearModel]:
    """Factory ``make_inoue(alpha_s=0.011, command_max_a=5.0)``."""
    return inoue_linear


@pytest.fixture
def inoue_plant() -> LinearModel:
    return inoue_linear()


@pytest.fixture
def hata_plant() -> LinearModel:
    return hata_linear()


@pytest.fixture(params=["inoue", "hata"])
def ball_plant(request: pytest.FixtureRequest) -> LinearModel:
    """Both balls, for tests that must hold for current and voltage mode."""
    return inoue_linear() if request.param == "inoue" else hata_linear()

