"""A rosbags typestore with the standard ROS 2 (kilted) types plus ``maglev_interfaces``.

The ``.msg`` files are found, in this order, in: the ``msg_dir`` argument, the
``MAGLEV_INTERFACES_MSG_DIR`` environment variable, ``share/maglev_interfaces/msg`` under each
``AMENT_PREFIX_PATH`` entry, and the source tree beside this package.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from .errors import BagFormatError, UnknownTypeError

PACKAGE = "maglev_interfaces"
ENV_MSG_DIR = "MAGLEV_INTERFACES_MSG_DIR"

# Message types the analysis looks for (topics are found by type, never by name).
GAP_MEASUREMENT = f"{PACKAGE}/msg/GapMeasurement"
COIL_CURRENT = f"{PACKAGE}/msg/CoilCurrent"
COIL_COMMAND = f"{PACKAGE}/msg/CoilCommand"
EXTERNAL_FORCE = f"{PACKAGE}/msg/ExternalForce"
PLANT_STATE = f"{PACKAGE}/msg/PlantState"
PLANT_EVENT = f"{PACKAGE}/msg/PlantEvent"
CONTROLLER_STATUS = f"{PACKAGE}/msg/ControllerStatus"


def find_msg_dir(msg_dir: Path | str | None = None) -> Path:
    """Directory holding ``maglev_interfaces``' ``.msg`` files.

    Parameters
    ----------
    msg_dir : Path or str, optional
        Use this directory; otherwise search as described in the module docstring.

    Raises
    ------
    BagFormatError
        No candidate directory contains a ``.msg`` file.
    """
    candidates: list[Path] = []
    if msg_dir is not None:
        candidates.append(Path(msg_dir))
    elif os.environ.get(ENV_MSG_DIR):
        candidates.append(Path(os.environ[ENV_MSG_DIR]))
    else:
        for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
            candidates.append(Path(prefix) / "share" / PACKAGE / "msg")
        # source tree: src/maglev_experiments/maglev_experiments/bags/ -> src/maglev_interfaces/msg
        candidates.append(Path(__file__).resolve().parents[3] / PACKAGE / "msg")
    for cand in candidates:
        if cand.is_dir() and any(cand.glob("*.msg")):
            return cand
    raise BagFormatError(candidates[0] if candidates else "msg_dir", f"no {PACKAGE} .msg files found")


def _build(msg_dir: Path) -> Typestore:
    store = get_typestore(Stores.ROS2_KILTED)
    types: dict = {}
    for path in sorted(msg_dir.glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(encoding="utf-8"), f"{PACKAGE}/msg/{path.stem}"))
    store.register(types)
    return store


@cache
def _cached(msg_dir: str) -> Typestore:
    return _build(Path(msg_dir))


def maglev_typestore(msg_dir: Path | str | None = None) -> Typestore:
    """Typestore with ``Stores.ROS2_KILTED`` and every ``maglev_interfaces`` message (cached per dir)."""
    return _cached(str(find_msg_dir(msg_dir).resolve()))


def message_definition(store: Typestore, msgtype: str) -> tuple[str, str]:
    """``(ros2msg definition text with dependencies, RIHS01 type hash)`` of ``msgtype``.

    Raises
    ------
    UnknownTypeError
        ``msgtype`` is not in ``store``.
    """
    if msgtype not in store.fielddefs:
        raise UnknownTypeError(f"message type {msgtype!r} is not in the typestore")
    msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
    return msgdef, store.hash_rihs01(msgtype)
