"""The params-file format of ``maglev param dump|load`` (ROS-free): round trip, node keys, refusals."""

from __future__ import annotations

import pytest
import yaml

from maglev_experiments.rig.param_file import ParamFileError, dump_params_file, node_key_matches, read_params_file

NODE = "/maglev_controller"


def test_dump_nests_dotted_names_and_reads_back_the_same_values() -> None:
    values = {"controller": "lqr", "pd.kp": 1500.0, "pd.kd": 12.5, "lqr.estimator": "difference",
              "rate_hz": 1000.0, "clip_command": True, "params": "", "gains": [1.0, 2.0], "n": 3,
              "deep.er.name": -1e-05}
    text = dump_params_file(NODE, values)
    assert yaml.safe_load(text) == {NODE: {"ros__parameters": {
        "controller": "lqr", "pd": {"kp": 1500.0, "kd": 12.5}, "lqr": {"estimator": "difference"},
        "rate_hz": 1000.0, "clip_command": True, "params": "", "gains": [1.0, 2.0], "n": 3,
        "deep": {"er": {"name": -1e-05}}}}}
    assert read_params_file(text, NODE) == values
    assert "params: ''" in text  # an empty text stays text for rcl's parser, not null


def test_a_value_and_a_group_of_one_name_cannot_be_dumped() -> None:
    with pytest.raises(ParamFileError, match=r"'pd' and 'pd\.kp'"):
        dump_params_file(NODE, {"pd": 1.0, "pd.kp": 2.0})


@pytest.mark.parametrize(("key", "node", "matches"), [
    ("/maglev_controller", NODE, True), ("maglev_controller", NODE, True), ("/**", NODE, True),
    ("/**/maglev_controller", "/rig/a/maglev_controller", True),
    ("/*/maglev_controller", "/rig/maglev_controller", True),
    ("/*/maglev_controller", NODE, False), ("/maglev_plant", NODE, False), ("/maglev_*", NODE, False),
    ("/rig/maglev_controller", NODE, False),
])
def test_node_keys_match_as_rcl_matches_them(key: str, node: str, matches: bool) -> None:
    assert node_key_matches(key, node) is matches


def test_a_later_matching_key_overrides_an_earlier_one() -> None:
    text = "/**:\n  ros__parameters:\n    a: 1\n    b: x\n/maglev_controller:\n  ros__parameters:\n    a: 2\n"
    assert read_params_file(text, NODE) == {"a": 2, "b": "x"}


@pytest.mark.parametrize(("text", "named"), [
    ("/maglev_controller: {ros__parameters: {a: 1}", ["f.yaml", "not valid YAML"]),
    ("- 1\n- 2\n", ["f.yaml", "map of node names", "list"]),
    ("/maglev_plant:\n  ros__parameters: {a: 1}\n", ["f.yaml", "no entry for node /maglev_controller",
                                                      "/maglev_plant"]),
    ("/maglev_controller:\n  a: 1\n", ["f.yaml", "/maglev_controller", "ros__parameters"]),
    ("/maglev_controller:\n  ros__parameters: [1, 2]\n", ["/maglev_controller", "ros__parameters"]),
    ("/maglev_controller:\n  ros__parameters:\n    pd: {kp: [1, a]}\n", ["/maglev_controller.ros__parameters.pd.kp",
                                                                        "one type"]),
    ("/maglev_controller:\n  ros__parameters:\n    pd: {kp: null}\n", ["ros__parameters.pd.kp", "None"]),
    ("/maglev_controller:\n  ros__parameters:\n    7: 1\n", ["ros__parameters", "7", "not text"]),
])
def test_a_malformed_file_is_refused_naming_the_field(text: str, named: list[str]) -> None:
    with pytest.raises(ParamFileError) as raised:
        read_params_file(text, NODE, source="f.yaml")
    for name in named:
        assert name in str(raised.value)
    assert isinstance(raised.value, ValueError)  # the CLI's one-line user error
