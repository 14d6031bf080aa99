model: ball_inoue
name: inoue2004_theory
source: "Inoue, Ishida, Ikeda 2004 (JSME C), eq. (10): theory parameters; force law eq. (2), motion eq. (5), current lag eq. (6)"
notes: >
  Printed in eq. (10): m = 0.615 kg, km = 62.817 N mm^2/A^2, delta = 2.148 mm, X0 = 5.25 mm,
  alpha = 0.011 s (I0 = 2.291 A is derived here from eq. (3), kP and kD belong to the controller).
  g = 9.8 m/s^2 reproduces the printed I0. Not given by the paper, chosen here:
  contact_gap_m = 0 (the body at the magnet face; the force stays finite there because delta > 0);
  drop_gap_m = 10.5 mm (= 2 X0, an assumed catcher/arm stop);
  ideal sensor: no quantisation (adc_bits = 0, dac_bits = 0), range 0..12 mm covering every
  reachable gap; current command limits Ic in [0, 10] A: the paper's model (5), (9) has no limit,
  Ic >= 0 assumes a unipolar amplifier and can clip the largest forced responses (override
  command_min_a with a negative value to reproduce the unconstrained model), 10 A (about 4.4 I0)
  is meant to be inactive; dac_span_a is unused while dac_bits = 0;
  max_substep_s = 0.125 ms (8 RK4 substeps at 1 kHz) keeps the per-sample gap error below 1e-10 m
  (measured, see tests/maglev_plant/test_plant_integrator.py).
parameters:
  gravity_m_s2: 9.8
  mass_kg: 0.615
  force_constant_n_m2_a2: 62.817e-6
  gap_offset_m: 2.148e-3
  setpoint_gap_m: 5.25e-3
  contact_gap_m: 0.0
  drop_gap_m: 10.5e-3
  sensor_min_m: 0.0
  sensor_max_m: 12.0e-3
  adc_bits: 0
  adc_span_m: 0.02
  dac_bits: 0
  max_substep_s: 1.25e-4
  command_min_a: 0.0
  command_max_a: 10.0
  dac_span_a: 20.0
  current_lag_s: 0.011
