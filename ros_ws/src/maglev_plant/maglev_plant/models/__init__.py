"""ROS-free plant models: the :class:`PlantModel` contract, the registry and the ball models.

Importing this package registers ``ball_inoue``, ``ball_hata`` and ``plate_hasegawa``.
"""

from maglev_plant.models.ball_hata import BallHata, HataParameters
from maglev_plant.models.ball_inoue import BallInoue, InoueParameters
from maglev_plant.models.base import ModelKernels, PlantEvent, PlantModel, StepResult
from maglev_plant.models.parameter_sets import load_model
from maglev_plant.models.plate_hasegawa import PlateHasegawa, PlateParameters
from maglev_plant.models.registry import list_models, model_class, register_model

__all__ = [
    "BallHata",
    "BallInoue",
    "HataParameters",
    "InoueParameters",
    "ModelKernels",
    "PlantEvent",
    "PlantModel",
    "PlateHasegawa",
    "PlateParameters",
    "StepResult",
    "list_models",
    "load_model",
    "model_class",
    "register_model",
]
