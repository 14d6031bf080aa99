"""Point the ROS wheels' exported cmake include paths at this venv.

The PyPI ROS 2 wheels were built under /opt/python/cp311-cp311; their
``*__rosidl_generator_pyExport.cmake`` files name that interpreter's include
directories, which do not exist here, and rosidl's generate step then fails
with "includes non-existent path". Usage: python fixup_rosidl_cmake.py VENV
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

import numpy

BUILDER_PY_INCLUDE = "/opt/python/cp311-cp311/include/python3.11"
BUILDER_NUMPY_INCLUDE = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"


def fix(venv: Path) -> int:
    """Rewrite every export file under ``venv/share``; return how many changed."""
    replacements = {
        BUILDER_PY_INCLUDE: sysconfig.get_paths()["include"],
        BUILDER_NUMPY_INCLUDE: numpy.get_include(),
    }
    changed = 0
    for path in (venv / "share").glob("*/cmake/*__rosidl_generator_pyExport.cmake"):
        text = path.read_text()
        new = text
        for old, replacement in replacements.items():
            new = new.replace(old, replacement)
        if new != text:
            path.write_text(new)
            changed += 1
    return changed


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: fixup_rosidl_cmake.py VENV")
    print(f"fixed {fix(Path(sys.argv[1]))} cmake export files", file=sys.stderr)
