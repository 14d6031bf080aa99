"""``maglev bag info``: what a bag holds and whether it is whole."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

from .accounting import accounting_from_json, check_counts
from .bulk import McapBag
from .errors import BagFormatError
from .manifest import METADATA_FILE, read_manifest
from .metadata import KEY_ACCOUNTING, parse_custom_data
from .repair import find_mcap_file, mcap_is_complete


def bag_info(bag_dir: Path | str) -> dict[str, Any]:
    """Summary of a bag as a JSON-able dict.

    Keys: ``path``, ``healthy``, ``message`` and, for a readable bag, ``version``, ``storage``,
    ``start_ns``, ``duration_s``, ``message_count``, ``topics`` (name, type, message_count),
    ``experiment``, ``sweep_steps`` (count), ``accounting`` (``complete``, ``lost``, ``mismatched``:
    the recorder's tally against both the manifest and the MCAP statistics).

    Raises
    ------
    BagFormatError
        ``bag_dir`` is not a bag directory.
    """
    bag_dir = Path(bag_dir)
    mcap_path = find_mcap_file(bag_dir)
    if not mcap_is_complete(mcap_path) or not (bag_dir / METADATA_FILE).is_file():
        return {
            "path": str(bag_dir),
            "healthy": False,
            "message": "unfinished recording (no MCAP summary or no metadata.yaml): "
            "run `maglev bag repair DIR`",
            "file_bytes": mcap_path.stat().st_size,
        }
    manifest = read_manifest(bag_dir)
    meta = parse_custom_data(manifest.get("custom_data"))
    manifest_counts = {
        t["topic_metadata"]["name"]: int(t["message_count"])
        for t in manifest.get("topics_with_message_count", [])
    }
    types = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["type"]
        for t in manifest.get("topics_with_message_count", [])
    }
    with McapBag(bag_dir) as bag:
        mcap_counts = {t.name: t.message_count for t in bag.topics()}
    problems = [
        f"{t}: metadata.yaml {manifest_counts.get(t)} vs MCAP {n}"
        for t, n in mcap_counts.items()
        if manifest_counts.get(t) != n
    ]
    accounting: dict[str, Any] | None = None
    if meta.accounting is not None:
        check = check_counts(accounting_from_json(meta.accounting), mcap_counts)
        accounting = {
            "complete": check.complete,
            "lost": check.lost,
            "mismatched": {t: list(v) for t, v in check.mismatched.items()},
        }
        if not check.complete:
            problems.append(f"accounting: lost {check.lost}, mismatched {sorted(check.mismatched)}")
    elif KEY_ACCOUNTING not in (manifest.get("custom_data") or {}):
        problems.append("no recorder accounting in the bag")
    if manifest.get("version") not in (8, 9):
        raise BagFormatError(
            bag_dir / METADATA_FILE, f"rosbag2 version {manifest.get('version')} is not 8 or 9"
        )
    return {
        "path": str(bag_dir),
        "healthy": not problems,
        "message": "; ".join(problems) or "complete",
        "version": manifest.get("version"),
        "storage": manifest.get("storage_identifier"),
        "start_ns": manifest["starting_time"]["nanoseconds_since_epoch"],
        "duration_s": manifest["duration"]["nanoseconds"] * 1e-9,
        "message_count": manifest.get("message_count"),
        "topics": [
            {"name": t, "type": types.get(t, ""), "message_count": n} for t, n in sorted(mcap_counts.items())
        ],
        "experiment": None if meta.experiment is None else asdict(meta.experiment),
        "sweep_steps": len(meta.sweep_steps),
        "accounting": accounting,
    }
