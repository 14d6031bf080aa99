"""``maglev controller set|get`` and ``maglev param set|get|list|describe|dump|load`` with no rig: one line, fast.

No node answers, so each call waits its ``--timeout`` (0.2 s) for the service and gives up: a
ParamClientError used to reach the user as a traceback.
"""

from __future__ import annotations

import pytest
from cli_error_helpers import check, every_case

NODE = "/maglev_cli_test_no_such_node"  # a name no rig uses, so a rig on this domain cannot interfere
FAST = ["--timeout", "0.2"]

CASES = {
    "controller set": [
        (["controller", "set", "lqr", "--node", NODE, *FAST], [NODE, "0.2 s"]),
        (["controller", "set", "lqr", "--node", NODE, *FAST, "--json"], [NODE, "set_parameters"]),
        (["controller", "set", "lqr", "--timeout", "nan"], ["--timeout", " s"]),
        (["controller", "set", "lqr", "--timeout", "0"], ["--timeout", "> 0"]),
        (["controller", "set", "lqr", "--node", "bad name!"], ["--node", "'bad name!'"]),
        (["controller", "set"], ["name"]),
    ],
    "controller get": [
        (["controller", "get", "--node", NODE, *FAST], [NODE, "get_parameters"]),
        (["controller", "get", "--timeout", "inf", "--json"], ["--timeout"]),
        (["controller", "get", "--timeout", "-1"], ["--timeout"]),
    ],
    "param set": [
        (["param", "set", NODE, "pd.kp", "1", *FAST], [NODE, "set_parameters"]),
        (["param", "set", "", "pd.kp", "1", *FAST], ["node", "''"]),
        (["param", "set", NODE, "bad name", "1", *FAST], ["name", "'bad name'"]),
    ],
    "param get": [
        (["param", "get", NODE, "controller", *FAST, "--json"], [NODE, "get_parameters"]),
        (["param", "get", "1node", "controller", *FAST], ["node", "'1node'"]),
    ],
    "param list": [
        (["param", "list", NODE, *FAST], [NODE, "list_parameters"]),
        (["param", "list", "bad name!", *FAST], ["node", "'bad name!'"]),
        (["param", "list", NODE, "--timeout", "soon"], ["--timeout", "'soon'"]),
    ],
    "param describe": [
        (["param", "describe", NODE, "controller", *FAST], [NODE, "describe_parameters"]),
        (["param", "describe", NODE, "bad name", *FAST], ["NAME", "'bad name'"]),
    ],
    "param dump": [
        (["param", "dump", NODE, *FAST, "--json"], [NODE, "list_parameters"]),
        (["param", "dump", NODE, "--output", "/no/such/dir/x.yaml"], ["--output", "/no/such/dir"]),
    ],
    "param load": [
        (["param", "load", NODE, "/no/such/file.yaml"], ["FILE", "/no/such/file.yaml"]),
        (["param", "load", NODE], ["FILE"]),
    ],
}


@pytest.mark.parametrize(("argv", "names"), every_case(CASES))
def test_refuses(argv, names, capfd):
    check(argv, names, capfd)


def test_a_domain_that_is_no_domain_is_one_line(capfd, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "abc")  # rclpy used to raise RCLError
    check(["controller", "get", *FAST], ["ROS_DOMAIN_ID", "'abc'"], capfd)
    monkeypatch.setenv("ROS_DOMAIN_ID", "300")  # over 232: the RTPS port overflows
    check(["param", "list", NODE, *FAST, "--json"], ["ROS_DOMAIN_ID", "232"], capfd)


@pytest.mark.parametrize(("text", "names"), [
    ("{ros__parameters: [", ["not valid YAML"]),
    ("/maglev_plant:\n  ros__parameters: {a: 1}\n", ["no entry for node " + NODE, "/maglev_plant"]),
    (NODE + ":\n  kp: 1\n", [NODE, "ros__parameters"]),
])
def test_load_refuses_a_malformed_file_before_it_looks_for_the_node(text, names, tmp_path, capfd):
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    check(["param", "load", NODE, str(path), "--timeout", "60"], [str(path), *names], capfd)  # no 60 s wait
