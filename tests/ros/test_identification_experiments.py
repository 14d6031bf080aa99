"""Hata's identification experiments (1998 ch. 5) through the recorded lock-step graph on ball_hata:
the force-law test (the body held on two shims, the voltage ramped down until it lets go) and the coil
sine test (the body clamped, a resistor in series, a voltage sine at two frequencies), each read back
from its bag: the plant's fixture events and currents, the parameter changes at their samples."""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np
import pytest
from experiment_helpers import per_sample
from maglev_interfaces.msg import PlantEvent
from rosbags.highlevel import AnyReader

from maglev_experiments.analysis.bag_analysis import bag_metadata
from maglev_experiments.protocols import (
    CoilSineProtocol,
    ForceLawProtocol,
    ProtocolError,
    get_protocol,
    protocol_from_dict,
)
from maglev_experiments.protocols.experiment_run import first_sample_at
from maglev_experiments.rig.graph import GraphOptions
from maglev_experiments.rig.session import SessionOptions, run_experiment
from maglev_plant.models import load_model

RATE_HZ = 1000.0
HATA = load_model("ball_hata").params  # hata1998: Tables 5.1.1, 5.1.5
GAPS_M = (3.0e-3, 8.0e-3)
TRAVEL_M = 1.0e-3
ADC_M = 1e-6  # a gap within this is that gap (the 16-bit ADC's count is 0.3 um)


def drop_off_current_a(gap_m: float) -> float:
    """Hata eq. (5.1) at f = M g: ``I* = (X + x0) sqrt(M g / k)`` (0.3027 A at 3 mm, 1.523 A at 8 mm)."""
    p = HATA
    return (gap_m + p.gap_offset_m) * math.sqrt(p.mass_kg * p.gravity_m_s2 / p.force_constant_n_m2_a2)


def _options() -> SessionOptions:
    return SessionOptions(graph=GraphOptions(model="ball_hata", controller="pd", rate_hz=RATE_HZ), attach="never",
                          domain_id=int(os.environ["ROS_DOMAIN_ID"]))


def _events(bag: Path) -> list[tuple[int, int, str]]:
    """``(sample_index, kind, detail)`` of every plant event in the bag."""
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/plant_events"]
        return [(int(m.sample_index), int(m.kind), str(m.detail))
                for m in (reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=conns))]


def _rebuilt(bag: Path):
    """The protocol as the bag's metadata describes it (its own fields), the metadata's parameters."""
    meta = bag_metadata(bag).experiment
    assert meta is not None
    names = {f.name for f in dataclasses.fields(get_protocol(meta.protocol))}
    params = meta.protocol_params
    return protocol_from_dict(meta.protocol, {k: v for k, v in params.items() if k in names}), params


def test_force_law_releases_the_body_once_per_shim_at_the_drop_off_current(tmp_path) -> None:
    currents = [drop_off_current_a(g) for g in GAPS_M]
    protocol = ForceLawProtocol.for_drop_off_currents(GAPS_M, currents, resistance_ohm=HATA.resistance_ohm,
                                                      start_margin=1.15, end_margin=0.85, hold_s=0.1, tail_s=0.05)
    bag = tmp_path / "force_law"
    params = {k: v for k, v in protocol.describe().items() if k != "protocol"}
    result = run_experiment("force_law", params, bag, _options())
    assert result.success, result.message
    assert result.recording["complete"]
    rebuilt, meta_params = _rebuilt(bag)
    assert rebuilt == protocol
    start = int(meta_params["start_sample_index"])

    def sample(t_s: float) -> int:
        return start + first_sample_at(t_s, RATE_HZ)

    # The plant's changes took effect at their own samples, the controller's from the second one.
    changes = meta_params["parameter_changes"]
    assert all(c["accepted"] for c in changes)
    first, second = (sample(seg.start_s) for seg in protocol.segments())
    hold = round(protocol.hold_s * RATE_HZ)
    assert [(c["node"], c["name"], c["sample_index"]) for c in changes] == [
        ("plant", "fixture_gap_m", first), ("plant", "fixture_travel_m", first),  # clamped on the first shim
        ("controller", "open_loop.command", first + 1), ("controller", "controller", first + 1),
        ("plant", "fixture_travel_m", first + hold),  # let go against it
        ("plant", "fixture_gap_m", second), ("plant", "fixture_travel_m", second), ("plant", "fixture_travel_m",
                                                                                    second + hold),
    ]
    assert first == start
    index, gap = per_sample(bag, "/gap")
    gap_m = dict(zip(index.tolist(), gap["gap_m"][:, 0].tolist(), strict=True))
    c_index, cur = per_sample(bag, "/coil_current")
    current_a = dict(zip(c_index.tolist(), cur["current_a"][:, 0].tolist(), strict=True))
    k_index, cmd = per_sample(bag, "/coil_command")
    command = dict(zip(k_index.tolist(), cmd["value"][:, 0].tolist(), strict=True))
    end = start + round(protocol.total_duration_s * RATE_HZ)
    assert command[start] != 0.0  # the first sample's command went out under the levitating law
    assert all(command[k] == 0.0 for k in range(start + 1, end))  # open_loop: the offset is the coil voltage

    released = [(k, detail) for k, kind, detail in _events(bag) if kind == PlantEvent.FIXTURE_RELEASED]
    kinds = {kind for _, kind, _ in _events(bag)}
    assert not kinds & {PlantEvent.CONTACT, PlantEvent.DROP}
    assert len(released) == len(GAPS_M), released  # one drop-off per shim
    for (k, detail), seg, expected in zip(released, protocol.segments(), currents, strict=True):
        seated, let_go = sample(seg.start_s), sample(seg.start_s + protocol.hold_s)
        assert let_go < k < sample(seg.end_s), detail  # after the clamp opened, before the segment ended
        assert abs(current_a[k] - expected) < 0.01 * expected, (detail, current_a[k], expected)
        # Seated at its sample: gap k shows the state before the change, gap k + 1 the shim.
        assert abs(gap_m[seated + 1] - seg.shim_gap_m) < ADC_M
        assert all(abs(gap_m[j] - seg.shim_gap_m) < ADC_M for j in range(seated + 1, k))  # held until then
        assert abs(gap_m[sample(seg.end_s) - 1] - (seg.shim_gap_m + TRAVEL_M)) < ADC_M  # fallen onto the floor
    assert abs(gap_m[second] - (GAPS_M[0] + TRAVEL_M)) < ADC_M  # still on the first fixture's floor


def test_coil_sine_current_follows_the_voltage_sine_at_each_frequency(tmp_path) -> None:
    protocol = CoilSineProtocol(frequencies_hz=(5.0, 40.0), settle_s=0.1, cycles=3, min_measure_s=0.1)
    bag = tmp_path / "coil_sine"
    params = {k: v for k, v in protocol.describe().items() if k != "protocol"}
    result = run_experiment("coil_sine", params, bag, _options())
    assert result.success, result.message
    rebuilt, meta_params = _rebuilt(bag)
    assert rebuilt == protocol
    start = int(meta_params["start_sample_index"])
    assert [(c["name"], c["sample_index"]) for c in meta_params["parameter_changes"]] == [
        ("fixture_gap_m", start), ("fixture_travel_m", start), ("series_resistor_ohm", start),
        ("open_loop.command", start + 1), ("controller", start + 1)]
    assert not [e for e in _events(bag) if e[1] in (PlantEvent.CONTACT, PlantEvent.DROP,
                                                     PlantEvent.FIXTURE_HELD, PlantEvent.FIXTURE_RELEASED)]
    index, gap = per_sample(bag, "/gap")
    end = start + round(protocol.total_duration_s * RATE_HZ)
    run = (index > start) & (index <= end)
    assert np.all(np.abs(gap["gap_m"][run, 0] - protocol.gap_m) < ADC_M)  # clamped at 5 mm throughout
    c_index, cur = per_sample(bag, "/coil_current")
    current = cur["current_a"][:, 0]
    r_total = HATA.resistance_ohm + protocol.series_resistor_ohm
    for seg in protocol.segments():
        k0, k1 = start + round(seg.start_s * RATE_HZ), start + round(seg.end_s * RATE_HZ)
        window = current[(c_index >= k0) & (c_index < k1)]
        periods = round((seg.end_s - seg.start_s) * seg.frequency_hz)
        spectrum = np.abs(np.fft.rfft(window - window.mean()))
        assert int(np.argmax(spectrum)) == periods, (seg, spectrum[:periods + 3])  # at the commanded frequency
        # The DC current is the bias through R + r; the sine's amplitude A / |R + r + j w L| (to the
        # sample-average and hold of the sampled voltage, < 1 % at 40 Hz and 1 kHz).
        assert window.mean() == pytest.approx(protocol.bias_voltage_v / r_total, rel=2e-3)
        w = 2 * math.pi * seg.frequency_hz
        amplitude = 2 * spectrum[periods] / window.size
        assert amplitude == pytest.approx(protocol.amplitude_v / abs(complex(r_total, w * HATA.inductance_h)),
                                          rel=0.02)


def test_a_shim_the_plant_refuses_aborts_the_goal_naming_node_parameter_and_reason(tmp_path) -> None:
    # ball_hata's contact gap is 2.5 mm (the force law is singular at -x0 = 1.76 mm): no 2 mm shim.
    result = run_experiment("force_law", {"gaps_m": [2.0e-3, 3.0e-3]}, tmp_path / "refused", _options())
    goal = result.goals[0]
    assert goal.outcome == "aborted" and not result.success
    assert goal.message.startswith("plant /maglev_plant rejected fixture_gap_m = 0.002, fixture_travel_m = 0.0 "
                                   "(set together): fixture_gap_m:"), goal.message
    assert "contact_gap_m" in goal.message
    assert goal.samples <= 1  # at the first sample
    # one atomic call: nothing of it was applied
    assert [(c["name"], c["accepted"]) for c in goal.summary["parameter_changes"]] == [
        ("fixture_gap_m", False), ("fixture_travel_m", False)]


def test_a_frequency_above_the_rigs_nyquist_rate_is_refused_before_the_bag_exists(tmp_path) -> None:
    with pytest.raises(ProtocolError, match="Nyquist") as info:
        run_experiment("coil_sine", {"frequencies_hz": [10.0, 500.0]}, tmp_path / "bag", _options())
    assert info.value.field == "frequencies_hz[1]"
    assert not (tmp_path / "bag").exists()
