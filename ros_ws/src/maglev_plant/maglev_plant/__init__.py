"""maglev_plant: nonlinear maglev plant models (ROS-free core) and, separately, the plant node.

The core (this package minus ``plant_node``) needs numpy, scipy, numba and pyyaml only.
"""

import importlib
from typing import Any

# Exports load on first use (PEP 562): ``import maglev_plant.process`` must stay light, because a
# node executable installs its signal handling from there before the heavy imports
# (numpy, numba kernels, rclpy) begin (see ``maglev_plant.entry``).
_EXPORTS = {
    "MaglevPlantError": "maglev_plant.errors",
    "ModelArgumentError": "maglev_plant.errors",
    "ModelDimensionError": "maglev_plant.errors",
    "ParameterError": "maglev_plant.errors",
    "UnknownModelError": "maglev_plant.errors",
    "LinearModel": "maglev_plant.linear",
    "ModelKernels": "maglev_plant.models",
    "PlantEvent": "maglev_plant.models",
    "PlantModel": "maglev_plant.models",
    "StepResult": "maglev_plant.models",
    "list_models": "maglev_plant.models",
    "load_model": "maglev_plant.models",
    "list_parameter_sets": "maglev_plant.models.parameter_sets",
    "load_parameter_set": "maglev_plant.models.parameter_sets",
}


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'maglev_plant' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


__all__ = [
    "LinearModel",
    "MaglevPlantError",
    "ModelArgumentError",
    "ModelDimensionError",
    "ModelKernels",
    "ParameterError",
    "PlantEvent",
    "PlantModel",
    "StepResult",
    "UnknownModelError",
    "list_models",
    "list_parameter_sets",
    "load_model",
    "load_parameter_set",
]
