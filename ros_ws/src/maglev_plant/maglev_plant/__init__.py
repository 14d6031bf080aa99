"""maglev_plant: nonlinear maglev plant models (ROS-free core) and, separately, the plant node.

The core (this package minus ``plant_node``) needs numpy, scipy, numba and pyyaml only.
"""

from maglev_plant.errors import (
    MaglevPlantError,
    ModelArgumentError,
    ModelDimensionError,
    ParameterError,
    UnknownModelError,
)
from maglev_plant.linear import LinearModel
from maglev_plant.models import (
    ModelKernels,
    PlantEvent,
    PlantModel,
    StepResult,
    list_models,
    load_model,
)
from maglev_plant.params import list_parameter_sets, load_parameter_set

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
