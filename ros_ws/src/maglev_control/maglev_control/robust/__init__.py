"""ROS-free robust control: mu analysis (mixed D,G upper and certified lower bounds),
H-infinity synthesis with pre-checks, D-K and D,G-K iteration, a registry of mu problems (the
papers' problems register themselves from ``maglev_experiments.repro``), order reduction and
controller files.

Heavy submodules are imported lazily by their own modules; this package exposes the
public API in one place.
"""

from maglev_control.robust.analysis import (
    RobustAnalysis,
    WorstCaseCurve,
    analyze,
    crossover_frequency,
    peak_summary,
    worst_case_gain,
)
from maglev_control.robust.blocks import Block, BlockStructure
from maglev_control.robust.controller_file import (
    ControllerFile,
    bumpless_state,
    discretize,
    load_controller_file,
    save_controller_file,
)
from maglev_control.robust.dgk import DGKOptions, dgk_iteration
from maglev_control.robust.dk import DKOptions, IterationRecord, SynthesisResult, dk_iteration
from maglev_control.robust.errors import (
    BlockStructureError,
    ControllerFileError,
    DimensionError,
    OptionError,
    RobustError,
    SynthesisInputError,
    UnknownNameError,
)
from maglev_control.robust.fitting import MagnitudeFit, fit_magnitude, fit_magnitude_auto
from maglev_control.robust.hinf import HinfOptions, HinfResult, check_hinf_assumptions, hinf_synthesis
from maglev_control.robust.lower import LowerBound, LowerBoundOptions, mu_lower_bound
from maglev_control.robust.mussv import MuBounds, MuOptions, mu_bounds
from maglev_control.robust.problems import MuProblem, get_problem, list_problems, register_problem
from maglev_control.robust.reduce import ReductionResult, reduce_controller, smallest_robust_order
from maglev_control.robust.synthesis import design_controller_file, get_method, list_methods
from maglev_control.robust.systems import freq_grid, freqresp, lft_lower, lft_lower_matrix, lft_upper_matrix
from maglev_control.robust.uncertain import (
    UncertainElement,
    UncertainSystem,
    additive_uncertainty,
    inverse_real_parameter,
    real_parameter,
)
from maglev_control.robust.upper import UpperBound, UpperBoundOptions, mu_upper_bound

__all__ = [
    "Block",
    "BlockStructure",
    "BlockStructureError",
    "ControllerFile",
    "ControllerFileError",
    "DGKOptions",
    "DKOptions",
    "DimensionError",
    "HinfOptions",
    "HinfResult",
    "IterationRecord",
    "LowerBound",
    "LowerBoundOptions",
    "MagnitudeFit",
    "MuBounds",
    "MuOptions",
    "MuProblem",
    "OptionError",
    "ReductionResult",
    "RobustAnalysis",
    "RobustError",
    "SynthesisInputError",
    "SynthesisResult",
    "UncertainElement",
    "UncertainSystem",
    "UnknownNameError",
    "UpperBound",
    "UpperBoundOptions",
    "WorstCaseCurve",
    "additive_uncertainty",
    "analyze",
    "bumpless_state",
    "check_hinf_assumptions",
    "crossover_frequency",
    "design_controller_file",
    "dgk_iteration",
    "discretize",
    "dk_iteration",
    "fit_magnitude",
    "fit_magnitude_auto",
    "freq_grid",
    "freqresp",
    "get_method",
    "get_problem",
    "hinf_synthesis",
    "inverse_real_parameter",
    "lft_lower",
    "lft_lower_matrix",
    "lft_upper_matrix",
    "list_methods",
    "list_problems",
    "load_controller_file",
    "mu_bounds",
    "mu_lower_bound",
    "mu_upper_bound",
    "peak_summary",
    "real_parameter",
    "reduce_controller",
    "register_problem",
    "save_controller_file",
    "smallest_robust_order",
    "worst_case_gain",
]
