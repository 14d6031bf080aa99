"""Periodic orbits of harmonically forced closed loops (ROS-free numerics).

Shooting (single and multiple) for kT-periodic orbits with Floquet multipliers, pseudo-arclength
continuation in frequency or any model/controller parameter with fold, period-doubling and
Neimark-Sacker location and period-doubling branch switching, brute-force diagrams by direct
integration, the linear stability boundary of the equilibrium, JSON/CSV/PNG outputs.
"""

from maglev_experiments.simulation.orbits.bifurcations import Bifurcation, switch_period_doubling
from maglev_experiments.simulation.orbits.bruteforce import Diagram, diagram
from maglev_experiments.simulation.orbits.continuation import Branch, BranchPoint, continue_branch, start_point
from maglev_experiments.simulation.orbits.errors import (
    OptionError,
    OrbitsError,
    SystemDefinitionError,
    UnknownNameError,
    UnsupportedOperationError,
)
from maglev_experiments.simulation.orbits.maglev import LoopSpec, build_loop
from maglev_experiments.simulation.orbits.options import ContinuationOptions, DiagramOptions, ShootingOptions
from maglev_experiments.simulation.orbits.parameter import continue_in_parameter
from maglev_experiments.simulation.orbits.response import ResponseCurve, response_curve
from maglev_experiments.simulation.orbits.shooting import OrbitResult, ShootingProblem, solve_orbit
from maglev_experiments.simulation.orbits.stability import StabilityLimit, growth_rate, stability_limit
from maglev_experiments.simulation.orbits.system import ForcedSystem

__all__ = [
    "Bifurcation",
    "Branch",
    "BranchPoint",
    "ContinuationOptions",
    "Diagram",
    "DiagramOptions",
    "ForcedSystem",
    "LoopSpec",
    "OptionError",
    "OrbitResult",
    "OrbitsError",
    "ResponseCurve",
    "ShootingOptions",
    "ShootingProblem",
    "StabilityLimit",
    "SystemDefinitionError",
    "UnknownNameError",
    "UnsupportedOperationError",
    "build_loop",
    "continue_branch",
    "continue_in_parameter",
    "diagram",
    "growth_rate",
    "response_curve",
    "solve_orbit",
    "stability_limit",
    "start_point",
    "switch_period_doubling",
]
