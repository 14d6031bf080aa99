"""Continuation of a periodic orbit in a model or controller parameter (``f0_n``, ``current_lag_s``, gains)
at a fixed forcing frequency, with the same detection and location of bifurcations."""

from __future__ import annotations

import numpy as np

from maglev_experiments.simulation.orbits.bifurcations import locate
from maglev_experiments.simulation.orbits.continuation import Branch, continue_branch, start_point
from maglev_experiments.simulation.orbits.errors import OptionError
from maglev_experiments.simulation.orbits.options import ContinuationOptions, ShootingOptions
from maglev_experiments.simulation.orbits.shooting import ShootingProblem
from maglev_experiments.simulation.orbits.system import FREQUENCY, ForcedSystem


def continue_in_parameter(
    system: ForcedSystem,
    parameter: str,
    freq_hz: float,
    to_value: float,
    *,
    period: int = 1,
    guess: np.ndarray | None = None,
    shooting: ShootingOptions | None = None,
    continuation: ContinuationOptions | None = None,
) -> Branch:
    """Follow the ``period``-T orbit at ``freq_hz`` from the parameter's current value to ``to_value``.

    Parameters
    ----------
    system : ForcedSystem
    parameter : str
        ``"f0_n"`` or a name of ``system.parameter_names`` (a plant field or a law setting).
    freq_hz : float
        Fixed forcing frequency (Hz).
    to_value : float
        End of the parameter interval (the start is the system's current value).
    guess : ndarray (n,), optional
        State at phase 0 to start Newton from (default: the unforced equilibrium).

    Returns
    -------
    Branch
        ``success`` False with ``message`` when the first orbit is not found or a step fails.
    """
    if parameter == FREQUENCY:
        raise OptionError("parameter", "use response_curve for the forcing frequency")
    start = system.value(parameter)
    if to_value == start:
        raise OptionError("to_value", f"equals the current value {start} of {parameter!r}")
    continuation = continuation or ContinuationOptions(param_scale=max(abs(to_value - start), 1e-12) / 8.0)
    problem = ShootingProblem(system, period, parameter, freq_hz, shooting)
    z0 = system.z_eq if guess is None else np.asarray(guess, dtype=float)
    first, msg = start_point(
        problem, problem.mesh_from(z0, start), start, continuation, np.sign(to_value - start)
    )
    if first is None:
        return Branch(period, parameter, (), (), False, f"no orbit at {parameter} = {start}: {msg}", problem)
    return continue_branch(problem, first, continuation, (start, to_value), locate=locate)
