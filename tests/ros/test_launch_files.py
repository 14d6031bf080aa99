"""The XML launch files and the per-parameter-set config files, as a full ROS 2 install would use them.

``launch`` is not installable here, so each launch file is read as launch would read it: every node's
executable is installed, every parameter it sets is one that node declares (nodes built in-process),
every ``$(var)`` is a declared argument and every argument is used, an include's arguments are the
included file's. Each config file starts the plant and the controller through
``--ros-args --params-file`` (real processes), and the plant levitates what the file names.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory
from node_processes import START_TIMEOUT_S, stop_and_time

from maglev_experiments.cli.up import executable

SRC = Path(__file__).resolve().parents[2] / "ros_ws" / "src"
LAUNCH_FILES = sorted(SRC.glob("*/launch/*.launch.xml"))
PARAMETER_SETS = sorted(p.stem for p in (SRC / "maglev_plant" / "maglev_plant" / "params").glob("*.yaml"))
VAR = re.compile(r"\$\(var ([A-Za-z_][A-Za-z0-9_]*)\)")
FIND_SHARE = re.compile(r"\$\(find-pkg-share ([a-z_]+)\)")


def _declared_parameters(ros_context, package: str, exe: str, tmp_path: Path) -> set[str]:
    """The parameters the node behind ``package``/``exe`` declares (built in-process, default values)."""
    if (package, exe) == ("maglev_plant", "plant"):
        from maglev_plant.plant_node import PlantNode as Built
    elif (package, exe) == ("maglev_control", "controller"):
        from maglev_control.controller_node import ControllerNode as Built
    elif (package, exe) == ("maglev_experiments", "experiment"):
        from maglev_experiments.nodes.experiment import ExperimentNode as Built
    elif (package, exe) == ("maglev_experiments", "recorder"):
        from maglev_experiments.nodes.recorder import RecorderNode

        node = RecorderNode(bag_dir=tmp_path / f"bag_{len(list(tmp_path.iterdir()))}", context=ros_context)
        names = set(node.get_parameters_by_prefix(""))
        node.close()
        node.destroy_node()
        return names
    else:
        raise AssertionError(f"no node known for {package}/{exe}")
    node = Built(context=ros_context)
    names = set(node.get_parameters_by_prefix(""))
    node.destroy_node()
    return names


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
def test_a_launch_file_names_installed_executables_and_parameters_their_nodes_declare(
        path: Path, ros_context, tmp_path: Path) -> None:
    root = ET.parse(path).getroot()
    assert root.tag == "launch"
    args = {a.get("name") for a in root.findall("arg")}
    used = set(VAR.findall(path.read_text(encoding="utf-8")))
    assert used == args, f"{path.name}: arguments used {sorted(used)} but declared {sorted(args)}"
    assert all(a.get("description") for a in root.findall("arg")), "every argument says what it is"
    nodes = root.findall("node")
    assert nodes or root.findall("include")
    for node in nodes:
        package, exe = node.get("pkg"), node.get("exec")
        assert Path(executable(package, exe)).is_file()
        params = {p.get("name") for p in node.findall("param")}
        declared = _declared_parameters(ros_context, package, exe, tmp_path)
        assert params <= declared, f"{path.name}: {package}/{exe} declares no {sorted(params - declared)}"
    for include in root.findall("include"):
        target = FIND_SHARE.sub(lambda m: get_package_share_directory(m.group(1)), include.get("file", ""))
        assert Path(target).is_file(), f"{path.name} includes {target}, which is not installed"
        theirs = {a.get("name") for a in ET.parse(target).getroot().findall("arg")}
        passed = {a.get("name") for a in include.findall("arg")}
        assert passed <= theirs, f"{path.name} passes {sorted(passed - theirs)} to {Path(target).name}"


def test_the_launch_files_are_installed_under_share_launch() -> None:
    for path in LAUNCH_FILES:
        installed = Path(get_package_share_directory(path.parents[1].name)) / "launch" / path.name
        assert installed.read_text(encoding="utf-8") == path.read_text(encoding="utf-8")


def _config(name: str) -> Path:
    return Path(get_package_share_directory("maglev_plant")) / "config" / f"{name}.yaml"


def test_every_shipped_parameter_set_has_an_installed_config_naming_its_model() -> None:
    import yaml

    assert {"hasegawa2006", "hata1998", "inoue2004_theory"} <= set(PARAMETER_SETS)
    for name in PARAMETER_SETS:
        nodes = yaml.safe_load(_config(name).read_text(encoding="utf-8"))
        model = load_model_name(name)
        for node in ("/**/maglev_plant", "/**/maglev_controller"):
            values = nodes[node]["ros__parameters"]
            assert values["model"] == model and values["params"] == name


def load_model_name(parameter_set: str) -> str:
    """The model a shipped parameter set is for (its file's ``model`` field)."""
    import yaml

    path = SRC / "maglev_plant" / "maglev_plant" / "params" / f"{parameter_set}.yaml"
    return str(yaml.safe_load(path.read_text(encoding="utf-8"))["model"])


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_a_config_file_starts_plant_and_controller_through_params_file(name: str, procs) -> None:
    config = ("--params-file", str(_config(name)))
    ctl = procs.start("controller", ros_args=config, name="controller")
    plant = procs.start("plant", "duration_s:=0.2", ros_args=config, name="plant", log_level="info")
    assert procs.wait(plant, START_TIMEOUT_S, ctl) == 0, procs.stderr(plant)[-2000:]
    model = load_model_name(name)
    assert f"{model} ({name})" in procs.stderr(plant)  # the plant says what it levitates
    assert procs.stdout_json(plant)["faulted"] is False
    code, _ = stop_and_time(ctl)
    assert code == 0, procs.stderr(ctl)[-2000:]
