"""Specs of the trial tests: short ball runs (0.6 s and 1.2 s at 1 kHz) so a trial takes milliseconds."""

from __future__ import annotations

from maglev_experiments.simulation.trials import ImpulseSpec, Randomisation, TrialSpec

# Every randomisation on: 1 um gap noise, +-50 um offsets, one sample of jitter, +-5 % resistance.
HATA_RANDOM = Randomisation(sensor_noise_std_m=1e-6, initial_gap_offset_m=50e-6, impulse_jitter_samples=1.0,
                            resistance_drift=0.05, resistance_field="resistance_ohm")


def hata_spec(**changes: object) -> TrialSpec:
    """ball_hata + lqr, 0.5 V s on the coil voltage at 0.1 s (about 0.1 mm peak), band 50 um."""
    values: dict[str, object] = dict(model="ball_hata", law="lqr", rate_hz=1000.0, duration_s=0.6,
                                     impulse=ImpulseSpec(0.5, pulse_s=0.002, at_s=0.1), band_m=50e-6,
                                     hold_s=0.1, randomisation=HATA_RANDOM, seed=7)
    values.update(changes)
    return TrialSpec(**values)  # type: ignore[arg-type]


def inoue_spec(**changes: object) -> TrialSpec:
    """ball_inoue + pd, 0.02 A s on the coil current at 0.1 s (about 1 mm peak), band 50 um."""
    values: dict[str, object] = dict(model="ball_inoue", law="pd", rate_hz=1000.0, duration_s=1.2,
                                     impulse=ImpulseSpec(0.02, pulse_s=0.002, at_s=0.1), band_m=50e-6,
                                     hold_s=0.1, randomisation=Randomisation(sensor_noise_std_m=1e-6,
                                                                             initial_gap_offset_m=50e-6,
                                                                             impulse_jitter_samples=1.0),
                                     seed=3)
    values.update(changes)
    return TrialSpec(**values)  # type: ignore[arg-type]
