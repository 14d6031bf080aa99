"""Monte-Carlo trials of a closed loop (impulse success rate and settling time, Hasegawa 2006 Sec. 6.3).

``run_trials(spec, n, scheduler="serial" | "local" | <Dask address or Client>)`` runs trial ``i`` with
conditions drawn from ``default_rng([spec.seed, i])`` (sensor noise, initial offsets, impulse jitter,
coil-resistance drift) on any registered plant model and control law, and returns a :class:`TrialSet`
with its :class:`TrialSummary`, JSON (``to_dict``) and CSV (``write_csv``) forms.
"""

from maglev_experiments.simulation.trials.conditions import TrialConditions, draw_conditions, pulse_samples
from maglev_experiments.simulation.trials.errors import SchedulerError, TrialsError, TrialSpecError
from maglev_experiments.simulation.trials.progress import ProgressBar, ProgressCallback
from maglev_experiments.simulation.trials.run import FailureReason, TrialResult, run_trial, settling
from maglev_experiments.simulation.trials.schedulers import (
    DaskScheduler,
    LocalPoolScheduler,
    Scheduler,
    SerialScheduler,
    get_scheduler,
    register_scheduler,
    run_trials,
)
from maglev_experiments.simulation.trials.spec import ImpulseSpec, Randomisation, TrialSpec
from maglev_experiments.simulation.trials.summary import TrialSet, TrialSummary, summarise

__all__ = [
    "DaskScheduler", "FailureReason", "ImpulseSpec", "LocalPoolScheduler", "ProgressBar", "ProgressCallback",
    "Randomisation", "Scheduler", "SchedulerError", "SerialScheduler", "TrialConditions", "TrialResult",
    "TrialSet", "TrialSpec", "TrialSpecError", "TrialSummary", "TrialsError", "draw_conditions",
    "get_scheduler", "pulse_samples", "register_scheduler", "run_trial", "run_trials", "settling",
    "summarise",
]
