"""The plant node's identification parameters on a running lock-step rig (ball_hata, 1 kHz): a fixture
(``fixture_gap_m``, ``fixture_travel_m``) and a series resistor (``series_resistor_ohm``) set at runtime
through the parameter services (``maglev param set``'s client, from a context of its own), taking effect
between two samples; a rejected value changes nothing and says why; the controller switched to
``open_loop`` the same way. The rig spins on a thread of its own; every wait is for a sample or a
message (a condition the plant's sample hook notifies), never a sleep."""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Callable, Iterator

import pytest
import rclpy
from maglev_interfaces.msg import PlantEvent
from rclpy.parameter import Parameter

from maglev_control.controller_node import ControllerNode
from maglev_experiments.rig.param_client import ParamClient
from maglev_plant.errors import ParameterError
from maglev_plant.graph_contract import PLANT_EVENTS, PLANT_STATE, subscription
from maglev_plant.plant_node import PlantNode
from maglev_plant.ros_spin import make_executor, spin_until
from maglev_plant.simulator import Fixture

RATE_HZ = 1000.0
WAIT_S = 60.0  # a loaded 2-core machine; the rig runs several times faster than real time
HATA = [Parameter("model", value="ball_hata"), Parameter("rate_hz", value=RATE_HZ)]


class Rig:
    """Plant + controller (+ a probe hearing plant_state and plant_events) spun on a thread."""

    def __init__(self, context, plant: PlantNode, controller: ControllerNode) -> None:
        self.plant, self.controller = plant, controller
        self.probe = rclpy.create_node("rig_probe", context=context)
        self.states: list[tuple[int, float, float]] = []  # (sample, gap, velocity) of plant_state
        self.events: list[PlantEvent] = []
        subscription(self.probe, PLANT_STATE, lambda m: self.states.append((m.sample_index, m.state[0], m.state[1])))
        subscription(self.probe, PLANT_EVENTS, self.events.append)
        self._sampled = threading.Condition()
        plant.on_sample = self._on_sample
        self.executor = make_executor(context)
        for node in (plant, controller, self.probe):
            self.executor.add_node(node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=spin_until, args=(self.executor, self._stop.is_set), daemon=True)

    def _on_sample(self, _index: int) -> None:
        with self._sampled:
            self._sampled.notify_all()

    def until(self, done: Callable[[], bool]) -> bool:
        """Wait (on the samples) until ``done()``; False after WAIT_S."""
        with self._sampled:
            return self._sampled.wait_for(done, timeout=WAIT_S)

    def samples_on(self, n: int) -> bool:
        target = self.plant.sim.index + n
        return self.until(lambda: self.plant.sim.index >= target)

    def kinds_since(self, start: int) -> list[int]:
        return [e.kind for e in self.events[start:]]

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        with self._sampled:
            self._sampled.notify_all()
        self._thread.join(timeout=30)
        self.executor.shutdown()
        for node in (self.probe, self.controller, self.plant):
            node.destroy_node()
        assert not self._thread.is_alive(), "the rig's spin thread did not end"


@contextlib.contextmanager
def hata_rig(ros_context, plant_params=(), controller_params=()) -> Iterator[Rig]:
    plant = PlantNode(context=ros_context, parameter_overrides=[*HATA, *plant_params])
    controller = ControllerNode(context=ros_context, parameter_overrides=[*HATA, *controller_params])
    rig = Rig(ros_context, plant, controller)
    rig.start()
    try:
        yield rig
    finally:
        rig.close()


def _set(node: str, values: dict) -> tuple[bool, str]:
    with ParamClient(node, timeout_s=WAIT_S) as client:
        return client.set_atomically(values)


def test_fixture_and_series_resistor_set_at_runtime_take_effect_between_samples(ros_context) -> None:
    with hata_rig(ros_context) as rig:
        plant = rig.plant
        assert rig.samples_on(100)  # levitating on the PD
        p = plant.sim.model.params

        # A fixture: the body seated on the shim at 4 mm (never a fault, whatever the PD then does).
        ok, reason = _set("/maglev_plant", {"fixture_gap_m": 4.0e-3})
        assert ok, reason
        assert plant.sim.fixture == Fixture(4.0e-3, 1.0e-3)
        # The controller switched to open_loop at 20 V (I -> 20/24.8 = 0.806 A > I*(4 mm) = 0.547 A), as
        # `ros2 param set /maglev_controller controller open_loop`: the body is pulled against the shim.
        ok, reason = _set("/maglev_controller", {"controller": "open_loop", "open_loop.command": 20.0})
        assert ok, reason
        assert rig.samples_on(1500)
        assert rig.controller.runtime_law == "open_loop"
        assert plant.sim.x[0] == 4.0e-3 and not plant.faulted
        assert set(rig.kinds_since(0)) <= {PlantEvent.FIXTURE_HELD, PlantEvent.FIXTURE_RELEASED,
                                           PlantEvent.SATURATION}
        e = float(plant.sim.model.actuate([20.0])[0][0])  # the voltage after the 12-bit DAC
        assert plant.sim.x[2] == pytest.approx(e / p.resistance_ohm, rel=1e-6)

        # The series resistor: the DC current becomes e / (R + r).
        ok, reason = _set("/maglev_plant", {"series_resistor_ohm": 1.30})
        assert ok, reason
        assert plant.sim.series_resistance_ohm == 1.30
        assert rig.samples_on(1500)
        assert plant.sim.x[2] == pytest.approx(e / (p.resistance_ohm + 1.30), rel=1e-6)

        # The shim moved to 4.5 mm: the body re-seated between two samples (no sample in between).
        n_states = len(rig.states)
        ok, reason = _set("/maglev_plant", {"fixture_gap_m": 4.5e-3})
        assert ok, reason
        assert rig.until(lambda: any(g == 4.5e-3 for _, g, _ in rig.states[n_states:]))
        gaps = [g for _, g, _ in rig.states[n_states:]]
        moved = gaps.index(4.5e-3)
        assert set(gaps[:moved]) <= {4.0e-3} and set(gaps[moved:]) == {4.5e-3}
        assert all(v == 0.0 for _, _, v in rig.states[n_states:])

        # Rejected values: each says which parameter and why, and nothing changes.
        index_before = plant.sim.index
        for values, field in (({"fixture_gap_m": 1.0e-3}, "fixture_gap_m"),  # above the magnet's contact gap
                              ({"fixture_gap_m": -1.0e-3}, "fixture_gap_m"),
                              ({"fixture_travel_m": 20e-3}, "fixture_travel_m"),  # the floor below the catcher
                              ({"series_resistor_ohm": -1.0}, "series_resistor_ohm"),
                              ({"series_resistor_ohm": math.nan}, "series_resistor_ohm"),
                              ({"series_resistor_ohm": 2.0, "fixture_gap_m": 13e-3}, "fixture_gap_m")):
            ok, reason = _set("/maglev_plant", values)
            assert not ok and field in reason, (values, reason)
            assert plant.sim.fixture == Fixture(4.5e-3, 1.0e-3) and plant.sim.series_resistance_ohm == 1.30
            assert all(plant.get_parameter(name).value == value for name, value in
                       (("fixture_gap_m", 4.5e-3), ("fixture_travel_m", 1.0e-3), ("series_resistor_ohm", 1.30)))
        ok, reason = _set("/maglev_plant", {"gap_noise_m": 1e-6})
        assert not ok and "read-only" in reason
        assert plant.sim.index > index_before  # it ran on meanwhile

        # 10 V: the current decays below I*(4.5 mm) = 0.669 A, the body drops off on to the floor.
        n_events = len(rig.events)
        ok, reason = _set("/maglev_controller", {"open_loop.command": 10.0})
        assert ok, reason
        assert rig.until(lambda: PlantEvent.FIXTURE_RELEASED in rig.kinds_since(n_events))
        assert rig.samples_on(500)
        assert plant.sim.x[0] == 5.5e-3 and not plant.faulted  # on the floor, 1 mm below the shim: silent
        released = next(ev for ev in rig.events[n_events:] if ev.kind == PlantEvent.FIXTURE_RELEASED)
        assert "left the fixture's shim at 4.500 mm" in released.detail

        # The same fixture_gap_m set again seats the body again (the next ramp of a force-law test):
        # at 10 V it drops off at once, a second FIXTURE_RELEASED.
        n_events, n_states = len(rig.events), len(rig.states)
        ok, reason = _set("/maglev_plant", {"fixture_gap_m": 4.5e-3})
        assert ok, reason
        assert rig.until(lambda: PlantEvent.FIXTURE_RELEASED in rig.kinds_since(n_events))
        assert rig.until(lambda: any(g < 5.0e-3 for _, g, _ in rig.states[n_states:]))  # back up from the floor
        assert rig.until(lambda: plant.sim.x[0] == 5.5e-3) and not plant.faulted
        assert PlantEvent.CONTACT not in rig.kinds_since(0) and PlantEvent.DROP not in rig.kinds_since(0)


def test_a_clamp_and_noise_from_the_start(ros_context) -> None:
    """fixture_gap_m with fixture_travel_m 0 from a params file or overrides: clamped from sample 0, on
    open_loop (coil off) nothing moves and nothing is reported; the noise parameters are read at start."""
    plant_params = [Parameter("fixture_gap_m", value=5.0e-3), Parameter("fixture_travel_m", value=0.0),
                    Parameter("current_noise_a", value=1e-3), Parameter("noise_seed", value=4)]
    with hata_rig(ros_context, plant_params, [Parameter("controller", value="open_loop")]) as rig:
        assert rig.samples_on(300)
        assert rig.plant.sim.fixture == Fixture(5.0e-3, 0.0) and rig.plant.sim.noise.current_a == 1e-3
        assert rig.until(lambda: len(rig.states) >= 200)
        assert {g for _, g, _ in rig.states} == {5.0e-3}
        assert not [e for e in rig.events if e.kind != PlantEvent.SATURATION] and not rig.plant.faulted


@pytest.mark.parametrize(
    ("params", "field"),
    [([*HATA, Parameter("fixture_gap_m", value=1.0e-3)], "fixture_gap_m"),
     ([Parameter("model", value="ball_inoue"), Parameter("series_resistor_ohm", value=1.3)], "series_resistor_ohm"),
     ([*HATA, Parameter("gap_noise_m", value=-1e-6)], "gap_noise_m"),
     ([*HATA, Parameter("noise_seed", value=-3)], "noise_seed")],
)
def test_bad_start_values_are_refused_naming_the_parameter(ros_context, params, field) -> None:
    """(The executable prints the one line and exits 2, as for any bad parameter.)"""
    with pytest.raises(ParameterError, match=f"^{field}: ") as info:
        PlantNode(context=ros_context, parameter_overrides=params)
    assert info.value.field == field


def test_open_loop_switched_in_the_in_process_graph_lets_a_held_body_drop_off_without_a_fault(ros_context) -> None:
    """``maglev up``'s graph (one process, the controller inside the plant's publishing call): the body
    seated on a 4 mm shim under the PD, then the law switched to open_loop at its default 0 V: the
    current decays below I*, the body drops on to the fixture's floor 1 mm below, and the run is no fault."""
    from maglev_experiments.rig.graph import GraphOptions, Switch, run_graph

    run = run_graph(GraphOptions(model="ball_hata", rate_hz=RATE_HZ, duration_s=0.6,
                                 plant_settings={"fixture_gap_m": 4.0e-3}),
                    switches=[Switch(0.3, "open_loop")], domain_id=ros_context.get_domain_id())
    assert [(law, ok) for _, law, ok, _ in run.switches] == [("open_loop", True)], run.switches
    assert run.samples == 600 and not run.faulted and not run.fault
    step_m = 0.02 / 2**16  # hata1998's 16-bit ADC over 20 mm
    assert run.gap_m[-1] == pytest.approx(5.0e-3, abs=step_m)  # resting on the floor
    assert min(run.gap_m) >= 4.0e-3 - step_m  # never above the shim
