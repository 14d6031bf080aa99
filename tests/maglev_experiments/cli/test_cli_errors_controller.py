"""``maglev controller set|get`` and ``maglev param set|get|list`` with no rig: one line, fast.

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
}


@pytest.mark.parametrize(("argv", "names"), every_case(CASES))
def test_refuses(argv, names, capfd):
    check(argv, names, capfd)


def test_a_domain_that_is_no_domain_is_one_line(capfd, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "abc")  # rclpy used to raise RCLError
    check(["controller", "get", *FAST], ["ROS_DOMAIN_ID", "'abc'"], capfd)
    monkeypatch.setenv("ROS_DOMAIN_ID", "300")  # over 232: the RTPS port overflows
    check(["param", "list", NODE, *FAST, "--json"], ["ROS_DOMAIN_ID", "232"], capfd)
