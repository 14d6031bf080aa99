"""Experiment protocols: deterministic excitation schedules, ROS-free.

A protocol maps a sample instant to the excitation held over that sample
(voice-coil force in N and an optional offset on every actuator input), and may
list parameter changes on the rig's nodes (a set point, a law, a fixture). The
experiment node publishes it in lock-step; the ROS-free runner applies the same
excitation, so both see identical inputs.
"""

from maglev_experiments.protocols.base import Excitation, ParameterChange, Protocol, ProtocolError
from maglev_experiments.protocols.coil_sine import CoilSineProtocol, SineSegment
from maglev_experiments.protocols.force_law import ForceLawProtocol, ForceLawSegment
from maglev_experiments.protocols.harmonic import HarmonicProtocol
from maglev_experiments.protocols.impulse import ImpulseProtocol
from maglev_experiments.protocols.registry import (
    get_protocol,
    list_protocols,
    protocol_from_dict,
    protocol_from_recorded,
)
from maglev_experiments.protocols.step import SetpointProtocol, StepProtocol
from maglev_experiments.protocols.sweep import SweepProtocol, SweepStepPlan

__all__ = [
    "CoilSineProtocol",
    "Excitation",
    "ForceLawProtocol",
    "ForceLawSegment",
    "HarmonicProtocol",
    "ImpulseProtocol",
    "ParameterChange",
    "Protocol",
    "ProtocolError",
    "SetpointProtocol",
    "SineSegment",
    "StepProtocol",
    "SweepProtocol",
    "SweepStepPlan",
    "get_protocol",
    "list_protocols",
    "protocol_from_dict",
    "protocol_from_recorded",
]
