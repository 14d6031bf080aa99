"""Errors of the experiment layer (runs, nodes, sessions); protocol fields raise ``ProtocolError``."""

from __future__ import annotations

from maglev_experiments.protocols.base import ProtocolError

__all__ = ["ExperimentError", "ExperimentStateError", "GraphError", "ProtocolError"]


class ExperimentError(RuntimeError):
    """An experiment could not run or did not finish; the message says why."""


class ExperimentStateError(ExperimentError):
    """An experiment object was used out of order (e.g. a second goal while one runs)."""


class GraphError(ExperimentError):
    """The ROS graph an experiment needs is not there (no plant, no controller, no action server)."""
