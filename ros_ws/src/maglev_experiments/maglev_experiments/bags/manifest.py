"""rosbag2 ``metadata.yaml`` (version 8 or 9): build, write atomically, read.

This is the manifest ``rosbags``, ``ros2 bag info`` and our analysis read. It is written once,
when a bag is closed, and rebuilt by :func:`maglev_experiments.bags.repair.repair_bag` after a crash.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import yaml
from rosbags.interfaces import Qos

from .errors import BagFormatError

METADATA_FILE = "metadata.yaml"
RosbagVersion = Literal[8, 9]


@dataclass(frozen=True)
class TopicEntry:
    """One topic of a bag: name, type, serialization, QoS, RIHS01 hash and message count."""

    name: str
    msgtype: str
    message_count: int
    type_description_hash: str = ""
    offered_qos_profiles: tuple[Qos, ...] = ()
    serialization_format: str = "cdr"


def qos_to_dicts(qos: Sequence[Qos]) -> list[dict[str, Any]]:
    """QoS profiles in the rosbag2 v9 form (enum names in lower case, times as sec/nsec)."""

    def dur(t: Any) -> dict[str, int]:
        return {"sec": int(t.sec), "nsec": int(t.nsec)}

    return [
        {
            "history": q.history.name.lower(),
            "depth": int(q.depth),
            "reliability": q.reliability.name.lower(),
            "durability": q.durability.name.lower(),
            "deadline": dur(q.deadline),
            "lifespan": dur(q.lifespan),
            "liveliness": q.liveliness.name.lower(),
            "liveliness_lease_duration": dur(q.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
        }
        for q in qos
    ]


def qos_to_yaml(qos: Sequence[Qos], version: RosbagVersion = 9) -> str:
    """QoS as the YAML string stored in MCAP channel metadata and in v8 manifests."""
    dicts = qos_to_dicts(qos)
    if version == 8:  # v8 stores enum values as integers
        for d, q in zip(dicts, qos, strict=True):
            for key in ("history", "reliability", "durability", "liveliness"):
                d[key] = getattr(q, key).value
    return yaml.safe_dump(dicts, default_flow_style=False).strip() if dicts else ""


def build_manifest(
    *,
    version: RosbagVersion,
    relative_file: str,
    topics: Sequence[TopicEntry],
    start_ns: int,
    end_ns: int,
    custom_data: Mapping[str, str],
    ros_distro: str = "kilted",
) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping. ``end_ns`` is the last message time (inclusive)."""
    count = sum(t.message_count for t in topics)
    start = int(start_ns) if count else 0
    duration = max(0, int(end_ns) - start) if count else 0
    return {
        "version": int(version),
        "storage_identifier": "mcap",
        "relative_file_paths": [relative_file],
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msgtype,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": (
                        qos_to_dicts(t.offered_qos_profiles)
                        if version >= 9
                        else qos_to_yaml(t.offered_qos_profiles, 8)
                    ),
                    "type_description_hash": t.type_description_hash,
                },
                "message_count": int(t.message_count),
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "files": [
            {
                "path": relative_file,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        "custom_data": dict(custom_data) or None,
        "ros_distro": ros_distro,
    }


def manifest_yaml(info: Mapping[str, Any]) -> str:
    """YAML text of the ``rosbag2_bagfile_information`` mapping alone (as embedded in MCAP)."""
    return yaml.safe_dump(dict(info), default_flow_style=False, sort_keys=False)


def write_manifest(bag_dir: Path, info: Mapping[str, Any]) -> Path:
    """Write ``metadata.yaml`` atomically (temporary file, then rename). Returns its path."""
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_suffix(".yaml.tmp")
    tmp.write_text(
        yaml.safe_dump(
            {"rosbag2_bagfile_information": dict(info)}, default_flow_style=False, sort_keys=False
        ),
        encoding="utf-8",
    )
    tmp.replace(path)
    return path


def read_manifest(bag_dir: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of ``bag_dir/metadata.yaml``.

    Raises
    ------
    BagFormatError
        The file is missing or is not a rosbag2 manifest.
    """
    path = Path(bag_dir) / METADATA_FILE
    if not path.is_file():
        raise BagFormatError(path, "missing (a crashed recording? run `maglev bag repair DIR`)")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise BagFormatError(path, f"is not valid YAML: {exc}") from None
    if not isinstance(data, dict) or "rosbag2_bagfile_information" not in data:
        raise BagFormatError(path, "has no rosbag2_bagfile_information")
    return data["rosbag2_bagfile_information"]
