"""Write numpy signals as a bag with the graph's message types (simulation output, test fixtures).

Messages are serialized in bulk: one sample message is serialized by rosbags, its CDR layout
compiled, and every row filled in through :meth:`~.cdr_layout.CdrLayout.encode`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys.store import Typestore

from .cdr_layout import compile_layout
from .metadata import ExperimentMetadata, SweepStep
from .recorder import BagRecorder, RecordingReport
from .typestore import COIL_CURRENT, EXTERNAL_FORCE, GAP_MEASUREMENT, maglev_typestore
from .writer import WriterOptions


def serialize_rows(
    store: Typestore,
    msgtype: str,
    stamps_ns: np.ndarray,
    fields: Mapping[str, np.ndarray],
    lengths: Mapping[str, int],
) -> np.ndarray:
    """``(n, size)`` CDR buffers of ``msgtype``, one per stamp, with ``fields`` written in.

    ``lengths`` gives the length of each sequence field (e.g. ``{"gap_m": 1, "in_range": 1}``);
    ``header.stamp`` and ``sample_index`` (0..n-1) are filled in from ``stamps_ns``.
    """
    cls = store.types[msgtype]
    header = store.types["std_msgs/msg/Header"](
        stamp=store.types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=""
    )
    kwargs: dict[str, Any] = {}  # field values of every type, as the message class takes them
    for name, desc in store.fielddefs[msgtype][1]:
        arg = desc[1]
        if name == "header":
            kwargs[name] = header
        elif name in lengths:
            base = arg[0][1][0]
            dtype = bool if base == "bool" else np.float64 if base.startswith("float") else np.int64
            kwargs[name] = np.zeros(lengths[name], dtype=dtype)
        else:
            base = desc[1][0] if desc[0] == Nodetype.BASE else ""  # (kept whole so the type checker narrows it)
            kwargs[name] = "" if base == "string" else False if base == "bool" else 0
    sample = bytes(store.serialize_cdr(cls(**kwargs), msgtype))
    layout = compile_layout(sample, msgtype, store.fielddefs)
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    values = {"header.stamp.sec": stamps // 1_000_000_000, "header.stamp.nanosec": stamps % 1_000_000_000}
    if "sample_index" in {c.name for c in layout.columns}:
        values["sample_index"] = np.arange(stamps.shape[0])
    values.update(
        {k: np.asarray(v).reshape(stamps.shape[0], -1) if k in lengths else v for k, v in fields.items()}
    )
    return layout.encode(values, stamps.shape[0])


def write_arrays_bag(
    path: Path | str,
    *,
    stamps_ns: np.ndarray,
    gap_m: np.ndarray,
    force_n: np.ndarray | None = None,
    current_a: np.ndarray | None = None,
    experiment: ExperimentMetadata | None = None,
    sweep_steps: Sequence[SweepStep] = (),
    topics: Mapping[str, str] | None = None,
    options: WriterOptions | None = None,
) -> RecordingReport:
    """Record sampled signals as ``/gap`` (GapMeasurement), ``/force`` (ExternalForce), ``/coil_current``.

    Parameters
    ----------
    stamps_ns : ndarray, shape (n,)
        Sample times, ns (header stamps and log times).
    gap_m : ndarray, shape (n,) or (n, sensors)
        Measured gaps, m.
    force_n : ndarray, shape (n,), optional
        External force, N.
    current_a : ndarray, shape (n,) or (n, coils), optional
        Coil currents, A.
    topics : mapping, optional
        Override topic names: keys ``gap``, ``force``, ``current``.
    """
    store = maglev_typestore()
    names = {"gap": "/gap", "force": "/force", "current": "/coil_current", **(topics or {})}
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    gap = np.asarray(gap_m, dtype=float).reshape(stamps.shape[0], -1)
    streams = [
        (
            names["gap"],
            GAP_MEASUREMENT,
            serialize_rows(
                store,
                GAP_MEASUREMENT,
                stamps,
                {"gap_m": gap, "in_range": np.ones_like(gap, bool)},
                {"gap_m": gap.shape[1], "in_range": gap.shape[1]},
            ),
        )
    ]
    if force_n is not None:
        streams.append(
            (
                names["force"],
                EXTERNAL_FORCE,
                serialize_rows(
                    store,
                    EXTERNAL_FORCE,
                    stamps,
                    {"force_n": np.asarray(force_n, float)},
                    {"actuator_offset": 0},
                ),
            )
        )
    if current_a is not None:
        cur = np.asarray(current_a, dtype=float).reshape(stamps.shape[0], -1)
        streams.append(
            (
                names["current"],
                COIL_CURRENT,
                serialize_rows(store, COIL_CURRENT, stamps, {"current_a": cur}, {"current_a": cur.shape[1]}),
            )
        )
    with BagRecorder(path, typestore=store, options=options, experiment=experiment) as rec:
        for step in sweep_steps:
            rec.add_sweep_step(step)
        for topic, msgtype, _ in streams:
            rec.add_topic(topic, msgtype)
        for k in range(stamps.shape[0]):
            t = int(stamps[k])
            for topic, msgtype, rows in streams:
                rec.receive(topic, msgtype, rows[k].tobytes(), t, sequence=k)
    return rec.close()
