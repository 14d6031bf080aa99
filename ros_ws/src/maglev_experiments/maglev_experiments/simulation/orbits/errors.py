"""Exceptions of ``maglev_experiments.simulation.orbits``; each subclasses the builtin it refines.

Bad input raises one of these. Numerical non-convergence is never an exception: it is a
result with ``success`` and ``message`` (see :class:`~maglev_experiments.simulation.orbits.shooting.OrbitResult`).
"""

from __future__ import annotations


class OrbitsError(Exception):
    """Base of every error raised by the periodic-orbit analysis."""


class OptionError(OrbitsError, ValueError):
    """An option or argument is out of range; ``field`` names it."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class SystemDefinitionError(OrbitsError, ValueError):
    """A forced system (kernels, parameter vector, shapes) is inconsistent; ``field`` names the part."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class UnknownNameError(OrbitsError, KeyError):
    """No method, parameter or figure is registered under the given name."""

    def __str__(self) -> str:  # KeyError quotes its argument; we want the sentence
        return str(self.args[0]) if self.args else ""


class UnsupportedOperationError(OrbitsError, NotImplementedError):
    """The requested analysis does not exist for this kind of system (e.g. frequency continuation of
    a sampled-data loop whose sample period is fixed)."""
