"""An identification experiment's recording as arrays on the protocol's time axis.

An identification bag (``maglev experiment force_law|coil_sine``, or ``maglev identify demo``) holds
the gap, the coil current, the controller's coil command and the experiment's forcing, one message
of each a sample, and its metadata names the protocol with its parameters. :func:`load_recording`
rebuilds the protocol (``protocol_from_dict``: the same segments the experiment ran) and lines the
four topics up by sample index. The coil voltage is the command plus the experiment's actuator
offset (what the amplifier was asked for: the analysis sees the rig as its user would, not the DAC's
quantised output). ROS-free.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from maglev_experiments.bags.bulk import McapBag, TopicArrays, read_topic_arrays
from maglev_experiments.bags.errors import LayoutError, TopicSelectionError
from maglev_experiments.bags.metadata import ExperimentMetadata
from maglev_experiments.bags.typestore import COIL_COMMAND, COIL_CURRENT, EXTERNAL_FORCE, GAP_MEASUREMENT
from maglev_experiments.identification.errors import RecordingError
from maglev_experiments.protocols import Protocol, ProtocolError, protocol_from_recorded

__all__ = ["IdentificationRecording", "load_recording"]


@dataclass(frozen=True)
class IdentificationRecording:
    """One identification run, sample by sample (every array has shape (n,)).

    ``time_s`` is protocol time (0 at the protocol's first sample); ``gap_m`` the first sensor's
    measured gap; ``current_a`` the first coil's measured current; ``voltage_v`` the coil voltage
    asked for over the sample that starts at ``time_s`` (command + actuator offset).
    """

    bag: Path
    protocol: Protocol
    metadata: ExperimentMetadata
    time_s: np.ndarray
    gap_m: np.ndarray
    current_a: np.ndarray
    voltage_v: np.ndarray

    @property
    def rate_hz(self) -> float:
        return float(self.metadata.sample_rate_hz)

    def window(self, start_s: float, end_s: float) -> slice:
        """The samples with ``start_s <= time_s < end_s``, as a slice."""
        lo, hi = np.searchsorted(self.time_s, [start_s, end_s], side="left")
        return slice(int(lo), int(hi))


def _by_index(arrays: TopicArrays, field: str, index: np.ndarray) -> np.ndarray:
    """``field``'s first entry per sample of ``index`` (a re-sent stalled sample counts once)."""
    idx = arrays.fields["sample_index"].astype(np.int64)
    values = arrays.fields[field]
    values = values[:, 0] if values.ndim == 2 else values
    order = np.argsort(idx, kind="stable")
    idx, values = idx[order], values[order]
    keep = np.concatenate(([True], np.diff(idx) != 0))
    idx, values = idx[keep], values[keep]
    pos = np.searchsorted(idx, index)
    found = (pos < idx.size) & (idx[np.minimum(pos, idx.size - 1)] == index)
    if not found.all():
        missing = index[~found]
        raise RecordingError(arrays.topic, f"no message for {missing.size} of {index.size} samples "
                                           f"(first: sample {int(missing[0])})")
    return np.asarray(values[pos], dtype=float)


def _offsets(bag_dir: Path, topic: str) -> TopicArrays:
    """The forcing topic's ``sample_index`` and ``actuator_offset`` as one column, 0 where a message
    carries none (the experiment node sends an empty list on samples without an offset, so the
    list's length changes within the topic and the bulk decoder refuses it: then per message)."""
    try:
        arrays = read_topic_arrays(bag_dir, topic)
    except LayoutError:
        arrays = _offsets_per_message(bag_dir, topic)
    offset = arrays.fields.get("actuator_offset")
    if offset is None or offset.ndim != 2 or not offset.shape[1]:
        arrays.fields["actuator_offset"] = np.zeros(len(arrays)) if offset is None or offset.ndim != 1 else offset
    else:
        arrays.fields["actuator_offset"] = offset[:, 0].astype(float)
    return arrays


def _offsets_per_message(bag_dir: Path, topic: str) -> TopicArrays:
    from rosbags.highlevel import AnyReader

    index, offset, log_time = [], [], []
    with AnyReader([Path(bag_dir)]) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        for connection, time_ns, raw in reader.messages(connections=connections):
            msg: Any = reader.deserialize(raw, connection.msgtype)
            index.append(int(msg.sample_index))
            offset.append(float(msg.actuator_offset[0]) if len(msg.actuator_offset) else 0.0)
            log_time.append(time_ns)
    return TopicArrays(topic, EXTERNAL_FORCE, np.asarray(log_time, dtype=np.int64),
                       {"sample_index": np.asarray(index, dtype=np.int64), "actuator_offset": np.asarray(offset)})


def load_recording(bag_dir: Path | str, protocol: str | tuple[str, ...] | None = None) -> IdentificationRecording:
    """The recording of the identification experiment in ``bag_dir``.

    ``protocol``: the protocol name(s) the bag must hold (an error names what it holds otherwise).

    Raises
    ------
    RecordingError
        No experiment metadata, another protocol, a topic missing, or samples missing from a topic
        (the error names the topic or the metadata field).
    """
    from maglev_experiments.analysis.bag_analysis import bag_metadata

    bag = Path(bag_dir)
    meta = bag_metadata(bag).experiment
    if meta is None:
        raise RecordingError("maglev.experiment", f"{bag} has no experiment metadata (not a maglev experiment bag)")
    wanted = (protocol,) if isinstance(protocol, str) else protocol
    if wanted and meta.protocol not in wanted:
        raise RecordingError("protocol", f"{bag} holds a {meta.protocol!r} experiment, not {' or '.join(wanted)}")
    params = dict(meta.protocol_params)
    t0_ns = params.get("t0_ns")
    if t0_ns is None:
        raise RecordingError("protocol_params.t0_ns", f"{bag}: the experiment never started (no t0_ns)")
    try:
        rebuilt = protocol_from_recorded(meta.protocol, params)
    except ProtocolError as exc:
        raise RecordingError(f"protocol_params.{exc.field}", f"{bag}: {exc}") from None
    with McapBag(bag) as reader:
        try:
            topics = {t: reader.topic_of_type(t) for t in (GAP_MEASUREMENT, COIL_CURRENT, COIL_COMMAND, EXTERNAL_FORCE)}
        except TopicSelectionError as exc:
            raise RecordingError("topics", f"{bag}: {exc}") from None
    gap = read_topic_arrays(bag, topics[GAP_MEASUREMENT])
    start = int(params.get("start_sample_index", 0))
    samples = round(rebuilt.total_duration_s * meta.sample_rate_hz)
    index = gap.fields["sample_index"].astype(np.int64)
    index = np.unique(index[(index >= start) & (index < start + samples)])
    if index.size < 2:
        raise RecordingError(topics[GAP_MEASUREMENT], f"{bag}: {index.size} samples of the experiment recorded")
    current = read_topic_arrays(bag, topics[COIL_CURRENT])
    command = read_topic_arrays(bag, topics[COIL_COMMAND])
    force = _offsets(bag, topics[EXTERNAL_FORCE])
    time_s = (index - start) / float(meta.sample_rate_hz)
    return IdentificationRecording(
        bag=bag,
        protocol=rebuilt,
        metadata=meta,
        time_s=time_s,
        gap_m=_by_index(gap, "gap_m", index),
        current_a=_by_index(current, "current_a", index),
        voltage_v=_by_index(command, "value", index) + _by_index(force, "actuator_offset", index),
    )

