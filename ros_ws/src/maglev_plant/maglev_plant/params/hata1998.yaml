model: ball_hata
name: hata1998
source: "Hata 1998 (JAIST master's thesis), ch. 3-4 (models), Tables 5.1.1 and 5.1.5 (identified values), appendix A (rig)"
notes: >
  Printed: M = 1.04 kg, X = 5.00 mm, x0 = -1.76 mm, k = 1.71e-4 N m^2/A^2 (Table 5.1.1);
  L0 = 0.859 H, R0 = 24.8 ohm (Table 5.1.5); amplifier +-50 V / +4 A (Table A.1); laser sensor
  0..10 mm over 0..10 V (A.2); 16-bit +-10 V ADC (Table A.2); 12-bit +-10 V DAC (Table A.3).
  g = 9.8 m/s^2 gives I0 = 0.791 A (printed 0.789 A), Kx = 6.29e3 N/m, Ki = 25.8 N/A.
  Chosen here: adc_span_m = 20 mm (the +-10 V ADC at the sensor's 1 V/mm: 0.305 um per count);
  dac_span_v = 100 V (the +-10 V DAC times an assumed amplifier gain of 5 V/V, so +-10 V maps to
  the +-50 V limit: 24.4 mV per count); current limits [0, 4] A (the amplifier is unipolar;
  the 3 A continuous rating is not modelled); contact_gap_m = 2.5 mm: the tangent-line force law
  (Table 5.1.1) is singular at X = -x0 = 1.76 mm, so the magnet face cannot be represented and the
  body is stopped 0.74 mm before the singularity (force at I0 there: 19 times the weight);
  drop_gap_m = 12 mm (an assumed catcher, beyond the 10 mm sensor range so the sensor saturates);
  coil_model = A is the thesis's nominal model. The eddy ladder (section 4.4) has no values in the
  thesis: R_f = R0, L_f = L0, R_ed1 = 3000 ohm, L_ed1 = 0.859 H, R_ed2 = 6000 ohm, L_ed2 = 0.859 H
  keep the coil impedance equal to R0 + s L0 below 10 Hz (L within 0.1 %), bring its equivalent
  inductance down to 0.651 H at 300 Hz (Table 5.1.5 L_min = 0.652 H, the top of the 1-300 Hz sine
  test) and put the ladder's extra poles at -2054 and -11973 rad/s (26 and 154 times 77.8 rad/s);
  eddy_force_current = terminal follows eq. (4.24) (force from i = i_f + i_ed1 + i_ed2).
  max_substep_s = 20 us keeps the per-sample gap error below 1e-10 m for every coil model
  (measured, see tests/maglev_plant/test_plant_integrator.py).
parameters:
  gravity_m_s2: 9.8
  mass_kg: 1.04
  force_constant_n_m2_a2: 1.71e-4
  gap_offset_m: -1.76e-3
  setpoint_gap_m: 5.00e-3
  contact_gap_m: 2.5e-3
  drop_gap_m: 12.0e-3
  sensor_min_m: 0.0
  sensor_max_m: 10.0e-3
  adc_bits: 16
  adc_span_m: 0.02
  dac_bits: 12
  max_substep_s: 2.0e-5
  command_min_v: -50.0
  command_max_v: 50.0
  dac_span_v: 100.0
  resistance_ohm: 24.8
  inductance_h: 0.859
  current_min_a: 0.0
  current_max_a: 4.0
  coil_model: A
  eddy_resistance_1_ohm: 3000.0
  eddy_inductance_1_h: 0.859
  eddy_resistance_2_ohm: 6000.0
  eddy_inductance_2_h: 0.859
  eddy_force_current: terminal
