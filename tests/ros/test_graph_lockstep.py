"""The ROS graph in lock-step, in one process (EventsExecutor, private context)."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_experiments.nodes.forcing import ForcingNode
from maglev_experiments.protocols import ImpulseProtocol
from maglev_experiments.rig.graph import GraphOptions, Switch, run_graph
from maglev_experiments.simulation.runner import design, run_loop
from maglev_plant.models import load_model

RATE_HZ = 1000.0
CASES = [("ball_inoue", "pd"), ("ball_inoue", "lqr"), ("ball_hata", "pd"), ("ball_hata", "lqr")]


def _impulse(duration_s: float) -> ImpulseProtocol:
    # 2 mN s over 2 ms: about 1/5 of a millimetre of deflection for either ball.
    return ImpulseProtocol(impulse=0.002, pulse_s=0.002, at_s=0.2, duration_s=duration_s)


@pytest.mark.parametrize(("model", "law"), CASES)
def test_levitates_from_offset_and_settles(model: str, law: str) -> None:
    # Released 0.3 mm below the set point: the gap must settle within 20 um by 1.5 s.
    run = run_graph(GraphOptions(model=model, controller=law, rate_hz=RATE_HZ, duration_s=1.5,
                                 initial_gap_offset_m=0.3e-3))
    setpoint = load_model(model).equilibrium()[0][0]
    assert not run.faulted
    assert run.samples == 1500
    assert run.gap_m.shape == (1501,)
    late = run.gap_m[run.sample_index >= 1000]
    assert np.max(np.abs(late - setpoint)) < 20e-6


@pytest.mark.parametrize(("model", "law"), CASES)
def test_impulse_decays(model: str, law: str) -> None:
    # Inoue Fig. 11: after a knock on the voice coil the response decays to the equilibrium.
    protocol = _impulse(2.0)
    run = run_graph(GraphOptions(model=model, controller=law, rate_hz=RATE_HZ, duration_s=2.0),
                    extra_nodes=lambda ctx: [ForcingNode(protocol, RATE_HZ, context=ctx)])
    dev = run.gap_m - run.gap_m[0]
    t = run.sample_index / RATE_HZ
    peak = np.max(np.abs(dev[(t > 0.2) & (t < 0.6)]))
    tail = np.max(np.abs(dev[t > 1.6]))
    assert not run.faulted
    assert peak > 5e-6, "the impulse must visibly move the ball (sensor resolution 0.3 um for Hata)"
    assert tail < 0.1 * peak


@pytest.mark.parametrize(("model", "law"), [("ball_inoue", "pd"), ("ball_hata", "lqr")])
def test_graph_reproduces_ros_free_runner(model: str, law: str) -> None:
    # Lock-step determinism: the graph's gap samples equal a plain loop over the same cores.
    protocol = _impulse(1.0)
    run = run_graph(GraphOptions(model=model, controller=law, rate_hz=RATE_HZ, duration_s=1.0,
                                 initial_gap_offset_m=0.1e-3),
                    extra_nodes=lambda ctx: [ForcingNode(protocol, RATE_HZ, context=ctx)])
    plant = load_model(model)
    ref = run_loop(plant, design(plant, law, RATE_HZ), rate_hz=RATE_HZ, duration_s=1.0, protocol=protocol,
                   initial_gap_offset_m=0.1e-3)
    np.testing.assert_array_equal(run.sample_index, np.arange(1001))
    assert np.max(np.abs(run.gap_m - ref.gap_m[:, 0])) < 1e-12
    assert np.ptp(ref.gap_m) > 50e-6  # the comparison covers a real transient, not a flat line


def test_switching_pd_lqr_pd_keeps_levitation() -> None:
    protocol = ImpulseProtocol(impulse=0.002, pulse_s=0.002, at_s=0.2, count=3, period_s=1.0, duration_s=3.0)
    run = run_graph(GraphOptions(model="ball_inoue", controller="pd", rate_hz=RATE_HZ, duration_s=3.0),
                    switches=[Switch(1.0, "lqr"), Switch(2.0, "pd")],
                    extra_nodes=lambda ctx: [ForcingNode(protocol, RATE_HZ, context=ctx)])
    assert [(law, ok) for _, law, ok, _ in run.switches] == [("lqr", True), ("pd", True)]
    assert not run.faulted
    dev = run.gap_m - run.gap_m[0]
    t = run.sample_index / RATE_HZ
    for t_switch in (1.0, 2.0):  # bumpless: no jump at the switch beyond the ongoing motion
        around = np.abs(dev[(t >= t_switch - 0.01) & (t < t_switch + 0.05)])
        assert np.max(around) < 20e-6
    assert np.max(np.abs(dev[t > 2.9])) < 20e-6


def test_realtime_mode_levitates_on_the_wall_clock() -> None:
    # Real time: a 1 kHz timer; the plant never waits, the latest command is held.
    run = run_graph(GraphOptions(model="ball_inoue", controller="lqr", rate_hz=RATE_HZ, mode="realtime",
                                 duration_s=0.5, initial_gap_offset_m=0.1e-3))
    assert run.samples == 500
    assert run.wall_s > 0.4  # it did not run ahead of the clock
    setpoint = load_model("ball_inoue").equilibrium()[0][0]
    assert not run.faulted
    assert abs(run.gap_m[-1] - setpoint) < 0.1e-3
