"""Shared pieces of the experiment/recorder ROS tests: session options, the unclipped set, bag reading."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from maglev_experiments.bags import read_topic_arrays
from maglev_experiments.cli.experiment import derived_parameter_set
from maglev_experiments.rig.graph import GraphOptions
from maglev_experiments.rig.session import SessionOptions


def options(
    rate_hz: float = 1000.0,
    *,
    params: str = "",
    timeout_s: float | None = None,
    attach: str = "never",
    discovery_s: float = 2.0,
) -> SessionOptions:
    """An in-process lock-step session on this test session's domain (tests/conftest.py)."""
    graph = GraphOptions(model="ball_inoue", params=params, controller="pd", rate_hz=rate_hz)
    return SessionOptions(
        graph=graph,
        attach=attach,
        timeout_s=timeout_s,
        discovery_s=discovery_s,
        domain_id=int(os.environ["ROS_DOMAIN_ID"]),
    )


def unclipped_params(tmp_path: Path) -> str:
    """Inoue's theory set with the current command unclipped, as the paper's model (5), (9)."""
    return str(derived_parameter_set("ball_inoue", "inoue2004_theory", {"command_min_a": -10.0}, tmp_path))


def per_sample(bag: Path, topic: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Unique ``sample_index`` values of ``topic`` in the bag (sorted) and the fields of their first copy."""
    arrays = read_topic_arrays(bag, topic)
    index = arrays.fields["sample_index"].astype(np.int64)
    unique, first = np.unique(index, return_index=True)
    return unique, {k: v[first] for k, v in arrays.fields.items()}
