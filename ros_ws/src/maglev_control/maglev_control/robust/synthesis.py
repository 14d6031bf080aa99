"""mu-synthesis methods by name (``"dk"``, ``"dgk"``) and the design-to-file pipeline.

A method is a class with a ``name`` and ``run(problem, fit_order, max_iter)``; register a
new one with ``register_method``. ``design_controller_file`` runs a method on a named
problem, optionally reduces the controller, re-analyses it (complex and mixed mu) and
writes a controller file (``maglev_control.robust.controller_file``).
"""

from __future__ import annotations

import abc
from dataclasses import replace
from pathlib import Path
from typing import Any, ClassVar

from maglev_control.robust.analysis import analyze
from maglev_control.robust.controller_file import save_controller_file
from maglev_control.robust.dgk import DGKOptions, dgk_iteration
from maglev_control.robust.dk import DKOptions, IterationCallback, SynthesisResult, dk_iteration
from maglev_control.robust.errors import UnknownNameError
from maglev_control.robust.problems import MuProblem, get_problem
from maglev_control.robust.reduce import reduce_controller


class SynthesisMethod(abc.ABC):
    """Contract of a synthesis method: ``run`` returns a ``SynthesisResult``."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""

    @abc.abstractmethod
    def run(
        self, problem: MuProblem, *, fit_order: int | None = None, max_iter: int | None = None,
        callback: IterationCallback | None = None,
    ) -> SynthesisResult:
        """Design a controller for ``problem``; ``callback(record, max_iter)`` after each iteration."""


class DKMethod(SynthesisMethod):
    name = "dk"
    description = "D-K iteration, complex mu (Hata's K_mu)"
    mixed_analysis: ClassVar[bool] = False

    def run(
        self, problem: MuProblem, *, fit_order: int | None = None, max_iter: int | None = None,
        callback: IterationCallback | None = None,
    ) -> SynthesisResult:
        opts = DKOptions(fit_order=fit_order, mixed_analysis=self.mixed_analysis)
        if max_iter is not None:
            opts = replace(opts, max_iter=max_iter)
        return dk_iteration(problem, opts, callback=callback)


class DKMixedMethod(DKMethod):
    name = "dk-mixed"
    description = "D-K iteration with D-scales from the mixed mu bound (Hata's K_mu-mix)"
    mixed_analysis = True


class DGKMethod(SynthesisMethod):
    name = "dgk"
    description = "D,G-K iteration for mixed mu, warm-started from D-K"

    def run(
        self, problem: MuProblem, *, fit_order: int | None = None, max_iter: int | None = None,
        callback: IterationCallback | None = None,
    ) -> SynthesisResult:
        opts = DGKOptions(dk=DKOptions(fit_order=fit_order))
        if max_iter is not None:
            opts = replace(opts, max_iter=max_iter)
        return dgk_iteration(problem, opts, callback=callback)


_METHODS: dict[str, type[SynthesisMethod]] = {}


def register_method(cls: type[SynthesisMethod]) -> type[SynthesisMethod]:
    _METHODS[cls.name] = cls
    return cls


for _cls in (DKMethod, DKMixedMethod, DGKMethod):
    register_method(_cls)


def list_methods() -> list[str]:
    return sorted(_METHODS)


def get_method(name: str) -> SynthesisMethod:
    try:
        return _METHODS[name]()
    except KeyError:
        raise UnknownNameError(
            f"no synthesis method named {name!r}; known: {', '.join(list_methods())}"
        ) from None


def design_controller_file(
    problem: str | MuProblem,
    method: str,
    out: str | Path,
    *,
    fit_order: int | None = None,
    reduce_to: int | None = None,
    max_iter: int | None = None,
    callback: IterationCallback | None = None,
) -> dict[str, Any]:
    """Design, (reduce,) analyse and save; returns a JSON-able summary. ``callback``: see ``dk_iteration``."""
    prob = get_problem(problem) if isinstance(problem, str) else problem
    res = get_method(method).run(prob, fit_order=fit_order, max_iter=max_iter, callback=callback)
    if not res.success or res.controller is None:
        return {"success": False, "message": res.message, "problem": prob.name, "method": method}
    k = res.controller
    reduction = None
    if reduce_to is not None and reduce_to < k.nstates:
        red = reduce_controller(prob, k, reduce_to)
        reduction = {"from": k.nstates, "to": red.order, "message": red.message, "stable": red.nominal_stable}
        if not red.nominal_stable:
            return {
                "success": False,
                "message": red.message,
                "problem": prob.name,
                "method": method,
                "reduction": reduction,
            }
        k = red.controller
    complex_a = analyze(prob, k, mixed=False).summary()
    mixed_a = analyze(prob, k, mixed=True).summary()
    design = {
        "problem": prob.name,
        "method": method,
        "message": res.message,
        "order": int(k.nstates),
        "peak_mu_design": res.peak_mu,
        "complex": complex_a,
        "mixed": mixed_a,
        "reduction": reduction,
        "history": [vars(h) for h in res.history],
        "reference": prob.description,
    }
    save_design(out, prob, k, design)
    return {"success": True, "path": str(out), **design}


def save_design(out: str | Path, prob: MuProblem, k: Any, design: dict[str, Any]) -> None:
    """Write ``k`` designed on ``prob`` as the ``mu`` controller file the node runs: the problem's own
    ``export`` when it has one, else the single-channel form (gap error, m -> coil voltage deviation, V)."""
    if prob.export is not None:
        prob.export(out, k, design)
        return
    save_controller_file(
        out,
        k,
        prob.nominal,
        kind="mu",
        input_names=("gap_error_m",),
        output_names=("coil_voltage_dev_v",),
        operating_point=prob.operating_point,
        plant_info={"model": prob.plant_model, "parameter_set": prob.parameter_set},
        design=design,
    )
