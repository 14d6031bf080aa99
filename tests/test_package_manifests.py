"""Each package.xml declares what its package imports, by the rosdep key a full ROS 2 install resolves,
and nothing it does not import; the licence it names is in the repository."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "ros_ws" / "src"
PYTHON_PACKAGES = ("maglev_plant", "maglev_control", "maglev_experiments")

#: import name -> rosdep key (ros/rosdistro rosdep/python.yaml; a "-pip" key installs from PyPI)
ROSDEP_KEY = {
    "numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml", "numba": "python3-numba",
    "matplotlib": "python3-matplotlib", "argcomplete": "python3-argcomplete", "tqdm": "python3-tqdm",
    "websockets": "python3-websockets",
    "control": "python-control-pip", "slycot": "python-slycot-pip",
    "rosbags": "python3-rosbags-pip", "mcap": "mcap-ros2-support",  # mcap-ros2-support brings mcap
    # ROS 2 packages are their own keys
    "rclpy": "rclpy", "std_msgs": "std_msgs", "builtin_interfaces": "builtin_interfaces",
    "rcl_interfaces": "rcl_interfaces", "rosgraph_msgs": "rosgraph_msgs", "diagnostic_msgs": "diagnostic_msgs",
    "ament_index_python": "ament_index_python", "maglev_interfaces": "maglev_interfaces",
    "maglev_plant": "maglev_plant", "maglev_control": "maglev_control",
}
#: optional imports with no rosdep key, installed from requirements/lock.txt (README, "Packages")
#: (foxglove-sdk: ``maglev view``'s server, on PyPI only)
PIP_ONLY_OPTIONAL = {"zstandard", "lz4", "distributed", "foxglove"}  # bag chunk compression; the Dask scheduler


def _imports(package: str) -> set[str]:
    """Top-level modules the package's own code imports, stdlib and itself left out."""
    found: set[str] = set()
    for path in (SRC / package / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                found |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return {name for name in found if name not in sys.stdlib_module_names and name not in ("__future__", package)}


def _declared(package: str) -> set[str]:
    root = ET.parse(SRC / package / "package.xml").getroot()
    return {e.text.strip() for tag in ("depend", "exec_depend") for e in root.iter(tag) if e.text}


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_every_import_is_declared_by_its_rosdep_key_and_every_declaration_is_used(package: str) -> None:
    imports = _imports(package)
    unknown = imports - set(ROSDEP_KEY) - PIP_ONLY_OPTIONAL
    assert not unknown, f"{package} imports {sorted(unknown)}: add each to ROSDEP_KEY (or PIP_ONLY_OPTIONAL)"
    wanted = {ROSDEP_KEY[name] for name in imports if name in ROSDEP_KEY}
    declared = _declared(package)
    assert wanted - declared == set(), f"{package}/package.xml lacks {sorted(wanted - declared)}"
    assert declared - wanted == set(), f"{package}/package.xml declares unused {sorted(declared - wanted)}"


@pytest.mark.parametrize("package", [*PYTHON_PACKAGES, "maglev_interfaces"])
def test_each_manifest_names_a_version_a_maintainer_and_the_licence_in_the_repository(package: str) -> None:
    root = ET.parse(SRC / package / "package.xml").getroot()
    version = root.findtext("version") or ""
    assert len(version.split(".")) == 3 and all(part.isdigit() for part in version.split("."))
    maintainer = root.find("maintainer")
    assert maintainer is not None and maintainer.get("email") and (maintainer.text or "").strip()
    assert root.findtext("license") == "Apache-2.0"
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert "Apache License" in text and "Version 2.0, January 2004" in text and "END OF TERMS AND CONDITIONS" in text


def test_the_optional_pip_modules_are_pinned_in_the_lock_file() -> None:
    lock = (ROOT / "requirements" / "lock.txt").read_text(encoding="utf-8").lower()
    distribution = {"foxglove": "foxglove-sdk"}  # (import name -> the name pip knows it by)
    for module in (*PIP_ONLY_OPTIONAL, "control", "slycot", "rosbags", "mcap", "mcap-ros2-support", "numba"):
        name = distribution.get(module, module)
        assert f"\n{name}==" in lock, f"{name} is not pinned in requirements/lock.txt"
