"""Identify a rig from its recordings (Hata 1998, chapter 5 and appendix B): ROS-free, arrays in.

* :mod:`.drop_off` -- the drop-off current of one shim segment (release time by a fit of the
  departure, current by a local line);
* :mod:`.force_law`, :mod:`.appendix_b`, :mod:`.selection` -- the ideal force law (5.2) (line or
  Hata's tangent), the non-ideal law (B.11), and which of the two the points support;
* :mod:`.coil` -- gain and phase of a sine test, then L and R by eq. (5.3), L0 and R0;
* :mod:`.nominal` -- Kx, Ki and Gnom (5.6) in closed form, a linearisation's poles and gain, and
  their comparison.

Figures: :mod:`.plots` (not imported here: matplotlib stays out of the numerical core).
"""

from .appendix_b import AppendixBForceLawFit, fit_appendix_b_force_law
from .coil import CoilParameters, SineResponse, coil_parameters, coil_parameters_from_responses, sine_response
from .drop_off import DropOffOptions, DropOffResult, drop_off_current
from .errors import IdentificationError, IdentificationInputError, RecordingError
from .force_law import ForceLawOperatingPoint, IdealForceLawFit, fit_ideal_force_law
from .nominal import (
    MagnetGains,
    ModelComparison,
    NominalModel,
    compare_models,
    hata_nominal,
    magnet_gains,
    nominal_from_linear,
)
from .selection import ForceLawSelection, select_force_law

__all__ = [
    "AppendixBForceLawFit",
    "CoilParameters",
    "DropOffOptions",
    "DropOffResult",
    "ForceLawOperatingPoint",
    "ForceLawSelection",
    "IdealForceLawFit",
    "IdentificationError",
    "IdentificationInputError",
    "MagnetGains",
    "ModelComparison",
    "NominalModel",
    "RecordingError",
    "SineResponse",
    "coil_parameters",
    "coil_parameters_from_responses",
    "compare_models",
    "drop_off_current",
    "fit_appendix_b_force_law",
    "fit_ideal_force_law",
    "hata_nominal",
    "magnet_gains",
    "nominal_from_linear",
    "select_force_law",
    "sine_response",
]
