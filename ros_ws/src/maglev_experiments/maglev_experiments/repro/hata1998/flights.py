"""Hata (1998) chapter 8 on the simulated rig: each controller file flown on the ``ball_hata`` plant node.

A flight is one recorded session through the ROS graph in lock-step (plant node, controller node
running the file with ``controller: mu``, experiment node, recorder): for each set point of
Table 8.2.1 (5.00, 4.10, 5.90 mm) the set point is changed through the controller's
``setpoint_gap_m`` parameter and held, then a step disturbance is added to the amplifier input
voltage towards the magnet, released, and the same step away from it (towards gravity).

The disturbance: "a step equivalent to about 2.85 times the ball's weight added to the input
voltage; this value is the amplifier's output limit" (section 8.1.1). We read it as the voltage
whose steady-state force equals 2.85 M g, ``de = 2.85 M g R0 / Ki`` (27.95 V with the hata1998 set:
``R0 I0 + de = 47.6 V``, just inside the +-50 V limit, which is what makes it "the limit").
It is computed at the 5.00 mm point from the model's own force law and used at every set point.
The thesis added it in the DSP ahead of the DAC, so the controller could command beyond +-50 V to
cancel it and only the sum was clipped; the flights therefore run the controller node with
``clip_command: false`` and the plant adds the step ahead of its DAC. (With the controller's own
output clipped at the amplifier limit, a -2.85 weight step leaves 50 - 47.6 = 2.4 V of headroom and
every design drops the ball.)

The quantities (Tables 8.2.1 / 8.2.2): per set point, the steady gap's average, mean absolute error
from the set point and standard deviation over the end of the hold; per disturbance direction,
the peak displacement from the pre-step gap ("displacement width") and the settling time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: Thesis Table 8.2.1 (K_mu, no disturbance) and 8.2.2 (with the 2.85 x weight step), mm.
THESIS_TABLE_8_2 = {
    4.10: {"average_mm": 4.02, "mean_abs_error_mm": 0.130, "std_mm": 0.0139, "width_up_mm": 0.792,
           "width_down_mm": 0.844},
    5.00: {"average_mm": 4.99, "mean_abs_error_mm": 0.0438, "std_mm": 0.0158, "width_up_mm": 0.767,
           "width_down_mm": 0.791},
    5.90: {"average_mm": 5.88, "mean_abs_error_mm": 0.0635, "std_mm": 0.0184, "width_up_mm": 0.817,
           "width_down_mm": 0.845},
}


@dataclass(frozen=True)
class FlightOptions:
    """The chapter-8 programme. Units: Hz, s, m.

    Attributes
    ----------
    rate_hz : float
        Sample rate of plant and controller node (the thesis ran 70-130 us; 10 kHz here).
    setpoints_m : tuple of float
        Set points flown in order (Table 8.2.1).
    hold_s : float
        Hold after each set-point change; the steady statistics use its last ``tail_s``.
    step_s : float
        How long each disturbance step is held.
    recover_s : float
        Time after the step's release before the next goal.
    weight_factor : float
        Disturbance size in ball weights (2.85: the amplifier limit).
    tail_s : float
        Steady-state window at the end of each hold, s.
    settle_band_m : float
        Band of the settling time after a disturbance step, m.
    """

    rate_hz: float = 10_000.0
    setpoints_m: tuple[float, ...] = (5.00e-3, 4.10e-3, 5.90e-3)
    hold_s: float = 0.8
    step_s: float = 0.6
    recover_s: float = 0.3
    weight_factor: float = 2.85
    tail_s: float = 0.2
    settle_band_m: float = 0.05e-3

    def __post_init__(self) -> None:
        for name in ("rate_hz", "hold_s", "step_s", "recover_s", "weight_factor", "tail_s", "settle_band_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a positive finite number, not {value!r}")
        if self.tail_s >= self.hold_s:
            raise ValueError(f"tail_s: must be shorter than hold_s = {self.hold_s}")
        if not self.setpoints_m:
            raise ValueError("setpoints_m: need at least one set point")


@dataclass(frozen=True)
class FlightSegment:
    """One goal of the programme: its protocol, parameters and what it measures."""

    protocol: str
    params: dict[str, Any]
    setpoint_m: float
    kind: str  # "hold" | "up" | "down"
    event_s: float  # time of the set-point change or the step within the goal


@dataclass
class FlightResult:
    """Per set point: steady statistics and both disturbance responses (SI), plus the session."""

    controller: str
    disturbance_v: float
    rows: list[dict[str, Any]] = field(default_factory=list)
    success: bool = True
    message: str = ""
    samples: int = 0
    wall_s: float = 0.0
    bag_dir: str = ""

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def disturbance_voltage_v(weight_factor: float, params_set: str = "hata1998") -> float:
    """Voltage step whose steady force is ``weight_factor`` ball weights: ``k M g R0 / Ki`` (V)."""
    from maglev_plant.models import kernels as kn
    from maglev_plant.models import load_model

    model = load_model("ball_hata", params_set)
    x_eq, _ = model.equilibrium()
    _, _, force_per_a = kn.magnet_force(float(x_eq[0]), float(x_eq[2]), model.kernels().params)
    p = model.params
    return float(weight_factor * p.mass_kg * p.gravity_m_s2 * p.resistance_ohm / force_per_a)


def flight_programme(options: FlightOptions, disturbance_v: float) -> list[FlightSegment]:
    """The goals of one flight, in order."""
    o = options
    segments: list[FlightSegment] = []
    step_duration = o.step_s + o.recover_s + 0.05
    for gap_m in o.setpoints_m:
        segments.append(FlightSegment(
            "setpoint", {"setpoint_gaps_m": [gap_m], "change_times_s": [0.0], "duration_s": o.hold_s},
            gap_m, "hold", 0.0))
        for kind, sign in (("up", 1.0), ("down", -1.0)):
            params = {"amplitude": sign * disturbance_v, "target": "actuators", "unit_hint": "V",
                      "at_s": 0.05, "hold_s": o.step_s, "duration_s": step_duration}
            segments.append(FlightSegment("step", params, gap_m, kind, 0.05))
    return segments


def analyze_flight(
    time_s: np.ndarray, gap_m: np.ndarray, segments: Sequence[FlightSegment], samples: Sequence[int],
    options: FlightOptions, controller: str, disturbance_v: float,
) -> FlightResult:
    """Table 8.2.x quantities from the recorded gap (``time_s`` from the session's first sample)."""
    from maglev_experiments.analysis.transient import TransientOptions, transient_metrics
    from maglev_experiments.protocols.experiment_run import first_sample_at

    result = FlightResult(controller, disturbance_v)
    rate = options.rate_hz
    index = np.rint(np.asarray(time_s) * rate).astype(np.int64)  # sample indices: no float-boundary slips
    start = 0
    rows: dict[float, dict[str, Any]] = {}
    for seg, n in zip(segments, samples, strict=True):
        inside = (index >= start) & (index < start + n)
        k, y = index[inside] - start, gap_m[inside]
        t = k / rate
        start += n
        row = rows.setdefault(seg.setpoint_m, {"setpoint_m": seg.setpoint_m})
        if seg.kind == "hold":
            tail = k >= k[-1] + 1 - round(options.tail_s * rate)  # the last tail_s * rate_hz samples
            row["average_m"] = float(np.mean(y[tail]))
            row["mean_abs_error_m"] = float(np.mean(np.abs(y[tail] - seg.setpoint_m)))
            row["std_m"] = float(np.std(y[tail]))
            continue
        k_event = first_sample_at(seg.event_s, rate)
        before = y[k < k_event]
        reference = float(np.mean(before)) if before.size else seg.setpoint_m
        during = k < k_event + round(options.step_s * rate)
        deviation = y[during] - reference
        row[f"width_{seg.kind}_m"] = float(np.max(np.abs(deviation)))
        # Settling while the step is held: the last 0.1 s of the hold is the new steady state.
        metrics = transient_metrics(t[during], y[during], t_event_s=seg.event_s, target_m=seg.setpoint_m,
                                    options=TransientOptions(band_m=options.settle_band_m,
                                                             tail_s=min(0.1, options.step_s / 3)))
        row[f"settling_{seg.kind}_s"] = metrics.settling_time_s
    result.rows = [rows[g] for g in options.setpoints_m]
    return result


def fly(
    controller_file: Path | str,
    bag_dir: Path | str,
    options: FlightOptions | None = None,
    *,
    name: str = "",
    domain_id: int | None = None,
    on_progress: Callable[[str], None] | None = None,
) -> FlightResult:
    """Fly ``controller_file`` (``controller: mu``) on the ball_hata plant node through the ROS graph.

    Runs in this process on a private DDS domain (``domain_id``, default derived from the pid)
    and records every topic to ``bag_dir``.
    """
    from maglev_experiments.analysis.bag_analysis import load_gap
    from maglev_experiments.rig.graph import GraphOptions
    from maglev_experiments.rig.session import SessionOptions, private_domain_id, run_experiments

    opts = options or FlightOptions()
    disturbance = disturbance_voltage_v(opts.weight_factor)
    segments = flight_programme(opts, disturbance)
    graph = GraphOptions(
        model="ball_hata", params="hata1998", controller="mu", rate_hz=opts.rate_hz,
        controller_settings={"mu.controller_file": str(controller_file), "clip_command": False},
        publish_state=False,
    )
    domain = domain_id if domain_id is not None else private_domain_id()
    session = run_experiments(
        [(s.protocol, s.params) for s in segments], bag_dir,
        SessionOptions(graph=graph, attach="never", domain_id=domain),
        on_feedback=None if on_progress is None else (lambda i, _fb: on_progress(f"goal {i + 1}/{len(segments)}")),
    )
    label = name or Path(controller_file).stem
    if not session.success:
        result = FlightResult(label, disturbance, success=False, message=session.message,
                              samples=session.samples, wall_s=session.wall_s, bag_dir=str(session.bag_dir))
        return result
    series = load_gap(session.bag_dir)
    time_s = (series.stamp_ns - series.stamp_ns[0]) * 1e-9
    result = analyze_flight(time_s, series.gap_m, segments, [g.samples for g in session.goals], opts,
                            label, disturbance)
    result.samples, result.wall_s, result.bag_dir = session.samples, session.wall_s, str(session.bag_dir)
    return result
