"""The forcing node: an experiment node started on one protocol at sample 0, without the action.

For each new sample ``k`` on ``gap`` it publishes ``force`` with ``sample_index = k`` (the
protocol's excitation at plant time ``k / rate_hz``); a lock-step plant with ``wait_for_force``
advances only once it has it, so the excitation each sample sees is deterministic. The per-sample
logic is the experiment node's (:class:`~maglev_experiments.nodes.experiment.ExperimentNode`);
after the protocol's end it answers with zero force.
"""

from __future__ import annotations

from typing import Any

from maglev_experiments.nodes.experiment import ExperimentNode
from maglev_experiments.protocols import Protocol


class ForcingNode(ExperimentNode):
    """``ExperimentNode`` running ``protocol`` from sample 0 (plant time = protocol time)."""

    def __init__(
        self,
        protocol: Protocol,
        rate_hz: float,
        n_actuators: int = 1,
        *,
        node_name: str = "maglev_forcing",
        **kwargs: Any,
    ) -> None:
        super().__init__(node_name=node_name, **kwargs)
        self.protocol = protocol
        self.dt_s = 1.0 / rate_hz
        self.n_actuators = n_actuators
        self.outcome = self.start(protocol, rate_hz=rate_hz, n_actuators=n_actuators, start_index=0)
