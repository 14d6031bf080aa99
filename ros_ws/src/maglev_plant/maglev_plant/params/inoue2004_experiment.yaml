model: ball_inoue
name: inoue2004_experiment
source: "Inoue, Ishida, Ikeda 2004 (JSME C), section 5, eq. (11)-(13): experimental rig"
notes: >
  Printed: equivalent mass m = 0.632 kg (arm l1 = 330 mm, l2 = 190 mm; m1 = 0.55, m2 = 0.14,
  m3 = 0.02 kg), km = 73.241 N mm^2/A^2, delta = 0.822 mm, X0 = 5.25 mm (I0 = 1.77 A is derived
  from eq. (3); kP = 1.337 A/mm and kD = 0.0155 A s/mm belong to the controller).
  alpha is NOT given for the rig: 0.011 s is taken from the theory set eq. (10).
  g = 9.8 m/s^2. The other choices are those of inoue2004_theory: contact_gap_m = 0 (magnet face),
  drop_gap_m = 10.5 mm (assumed stop), ideal sensor (no quantisation, range 0..12 mm), Ic in [0, 10] A,
  max_substep_s = 0.125 ms.
parameters:
  gravity_m_s2: 9.8
  mass_kg: 0.632
  force_constant_n_m2_a2: 73.241e-6
  gap_offset_m: 0.822e-3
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
