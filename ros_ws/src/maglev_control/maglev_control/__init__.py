"""ROS-free controller core: linear laws, their registry, the runtime and nominal analysis."""

from maglev_control import laws as _laws  # noqa: F401  (registers the built-in laws)
from maglev_control.bumpless import SwitchReport
from maglev_control.controller import LinearController
from maglev_control.design import (
    StabilityReport,
    check_nominal_stability,
    closed_loop,
    design_controller,
    validate_controller,
)
from maglev_control.errors import (
    ControllerDimensionError,
    ControllerRejected,
    LawDesignError,
    LawRegistrationError,
    MaglevControlError,
    MeasurementError,
    SettingsError,
    UnknownLawError,
)
from maglev_control.kernel import ControllerKernelData, controller_step, pack_controller
from maglev_control.laws import (
    LQRLaw,
    LQRSettings,
    OpenLoopLaw,
    OpenLoopSettings,
    PDGains,
    PDLaw,
    PDSettings,
    design_pd_by_lqr,
)
from maglev_control.registry import ControlLaw, get_law, list_laws, register_law
from maglev_control.runtime import ControllerRuntime
from maglev_control.settings import LawSettings, SettingSpec, describe_settings, setting

__all__ = [
    "ControlLaw", "ControllerDimensionError", "ControllerKernelData", "ControllerRejected",
    "ControllerRuntime", "LQRLaw", "LQRSettings", "LawDesignError", "LawRegistrationError", "LawSettings",
    "LinearController", "MaglevControlError", "MeasurementError", "OpenLoopLaw", "OpenLoopSettings", "PDGains",
    "PDLaw", "PDSettings", "SettingSpec", "SettingsError", "StabilityReport", "SwitchReport", "UnknownLawError",
    "check_nominal_stability", "closed_loop", "controller_step", "describe_settings", "design_controller",
    "design_pd_by_lqr", "get_law", "list_laws", "pack_controller", "register_law", "setting",
    "validate_controller",
]
