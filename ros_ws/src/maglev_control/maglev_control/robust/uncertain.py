"""Uncertain-system builder: pull real, complex and full-block uncertainties out into M-Delta form.

An uncertain element is a small system in LFT form with inputs ``(signals..., w...)`` and
outputs ``(signals..., z...)`` and the ``Block`` that closes ``w = Delta z``; known
subsystems and summing junctions are python-control systems with named signals.
``UncertainSystem.pull_out()`` interconnects everything by signal name and returns the
generalized plant ``P`` with inputs ``[w_1, ..., w_K, inputs]`` and outputs
``[z_1, ..., z_K, outputs]`` plus the block structure of ``diag(Delta_1, ..., Delta_K)``.
Each element's ``w`` and ``z`` are normalised so that ``||Delta_k|| <= 1`` is its range.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from maglev_control.robust.blocks import Block, BlockStructure
from maglev_control.robust.errors import DimensionError
from maglev_control.robust.systems import as_ss


@dataclass(frozen=True)
class UncertainElement:
    """An uncertain element ``[signals_out; z] = system [signals_in; w]``, ``w = Delta z``."""

    name: str
    block: Block
    system: ct.StateSpace
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def __post_init__(self) -> None:
        sys = as_ss(self.system, self.name)
        if sys.ninputs != len(self.inputs) + self.block.rows:
            raise DimensionError(
                self.name,
                f"system has {sys.ninputs} inputs, expected {len(self.inputs)} signals + {self.block.rows} w",
            )
        if sys.noutputs != len(self.outputs) + self.block.cols:
            raise DimensionError(
                self.name,
                f"system has {sys.noutputs} outputs, expected "
                f"{len(self.outputs)} signals + {self.block.cols} z",
            )
        object.__setattr__(self, "system", sys)

    @property
    def w_names(self) -> list[str]:
        return [f"{self.name}_w{i}" for i in range(self.block.rows)]

    @property
    def z_names(self) -> list[str]:
        return [f"{self.name}_z{i}" for i in range(self.block.cols)]

    def named(self) -> ct.StateSpace:
        return ct.ss(
            self.system.A,
            self.system.B,
            self.system.C,
            self.system.D,
            name=self.name,
            inputs=[*self.inputs, *self.w_names],
            outputs=[*self.outputs, *self.z_names],
        )


def real_parameter(name: str, nominal: float, spread: float, *, input: str, output: str) -> UncertainElement:
    """``output = (nominal + spread * delta) * input``, ``delta`` real in [-1, 1]."""
    d = np.array([[nominal, spread], [1.0, 0.0]])
    return UncertainElement(name, Block("real", 1, 1), as_ss(d), (input,), (output,))


def inverse_real_parameter(
    name: str, nominal: float, spread: float, *, input: str, output: str
) -> UncertainElement:
    """``output = input / (nominal + spread * delta)`` (e.g. a mass), needs ``|spread| < |nominal|``."""
    if not abs(spread) < abs(nominal):
        raise DimensionError(name, f"spread {spread} must be smaller than nominal {nominal} in magnitude")
    g = 1.0 / nominal
    d = np.array([[g, -spread * g], [g, -spread * g]])
    return UncertainElement(name, Block("real", 1, 1), as_ss(d), (input,), (output,))


def additive_uncertainty(
    name: str,
    nominal: object,
    weight: object,
    *,
    inputs: tuple[str, ...],
    outputs: tuple[str, ...],
    kind: str = "complex",
) -> UncertainElement:
    """``outputs = (nominal + Delta weight) inputs``: ``z = weight inputs``, ``outputs += w``.

    ``kind="complex"`` needs a SISO element (one complex scalar); ``"full"`` gives a full
    block of size ``len(outputs) x rows(weight)``.
    """
    g, wt = as_ss(nominal, f"{name}.nominal"), as_ss(weight, f"{name}.weight")
    if g.ninputs != len(inputs) or g.noutputs != len(outputs) or wt.ninputs != len(inputs):
        raise DimensionError(name, "nominal / weight sizes do not match the signal lists")
    nz, nw = wt.noutputs, len(outputs)
    if kind == "complex":
        if nz != 1 or nw != 1:
            raise DimensionError(name, "a complex scalar uncertainty needs a SISO element")
        block = Block("complex", 1, 1)
    elif kind == "full":
        block = Block("full", nw, nz)
    else:
        raise DimensionError("kind", f"must be 'complex' or 'full', not {kind!r}")
    # [outputs; z] = [[G, I], [W, 0]] [inputs; w]
    top = _hstack(g, as_ss(np.eye(nw)))
    bottom = _hstack(wt, as_ss(np.zeros((nz, nw))))
    sys = _vstack(top, bottom)
    return UncertainElement(name, block, sys, tuple(inputs), tuple(outputs))


def _hstack(a: ct.StateSpace, b: ct.StateSpace) -> ct.StateSpace:
    """``[a b]``: shared output, separate inputs."""
    n1, n2 = a.nstates, b.nstates
    return ct.ss(
        np.block([[a.A, np.zeros((n1, n2))], [np.zeros((n2, n1)), b.A]]),
        np.block([[a.B, np.zeros((n1, b.ninputs))], [np.zeros((n2, a.ninputs)), b.B]]),
        np.hstack([a.C, b.C]),
        np.hstack([a.D, b.D]),
    )


def _vstack(a: ct.StateSpace, b: ct.StateSpace) -> ct.StateSpace:
    """``[a; b]``: shared input, separate outputs."""
    n1, n2 = a.nstates, b.nstates
    return ct.ss(
        np.block([[a.A, np.zeros((n1, n2))], [np.zeros((n2, n1)), b.A]]),
        np.vstack([a.B, b.B]),
        np.block([[a.C, np.zeros((a.noutputs, n2))], [np.zeros((b.noutputs, n1)), b.C]]),
        np.vstack([a.D, b.D]),
    )


@dataclass(frozen=True)
class UncertainSystem:
    """Known subsystems (named python-control systems) plus uncertain elements.

    ``inputs`` / ``outputs`` are the external signals of the generalized plant, in
    order (put the measured outputs and the control inputs last).
    """

    elements: tuple[UncertainElement, ...]
    known: tuple[ct.InputOutputSystem, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def structure(self) -> BlockStructure:
        return BlockStructure(tuple(e.block for e in self.elements))

    def pull_out(self) -> tuple[ct.StateSpace, BlockStructure]:
        """Generalized plant ``P`` ([w..., inputs] -> [z..., outputs]) and the structure."""
        if not self.elements:
            raise DimensionError("elements", "an uncertain system needs at least one uncertain element")
        w = [n for e in self.elements for n in e.w_names]
        z = [n for e in self.elements for n in e.z_names]
        syslist = [*self.known, *(e.named() for e in self.elements)]
        sys = ct.interconnect(
            syslist, inplist=[*w, *self.inputs], outlist=[*z, *self.outputs], check_unused=False
        )
        p = ct.ss(sys.A, sys.B, sys.C, sys.D, inputs=[*w, *self.inputs], outputs=[*z, *self.outputs])
        return p, self.structure()
