model: plate_hasegawa
name: hasegawa2006_rig
source: "Hasegawa et al. 2006 rig (Table 1) with the plate physics its 5-mode design model leaves out"
notes: >
  A rig plant with the plate physics the paper's 5-mode design model (hasegawa2006) leaves out; laws are
  designed on hasegawa2006. Everything is hasegawa2006 except:
  Modes: every free-free product (i, j) with i, j <= 4 whose frequency is at most 30 Hz on the 0.3 mm
  plate, 21 modes: the paper's 5 first, then by frequency (2,0) 2.72, (2,1) 5.40, (1,2) 6.72, (3,0) 7.49,
  (3,1) 10.2, (2,2) 11.1, (0,3) 13.3, (4,0) 14.7, (1,3) 15.0, (3,2) 16.9, (4,1) 17.3, (2,3) 19.8,
  (4,2) 24.4, (0,4) 26.1, (3,3) 26.5, (1,4) 27.6 Hz (0.3 mm; they scale with h). The next ones (32 Hz
  and up) are left out: their Kelvin-Voigt damping ratios exceed 10 % (the damping grows with
  frequency), and their net stiffness with the magnets is positive and large. The low elastic modes
  are barely damped: (2,0) has a damping ratio of 0.9 %. At the magnet positions of hasegawa2006 (40 mm
  pair pitch), (2,0) and (2,1) have a negative net stiffness on the 0.3 mm plate (the magnets' 2F/g
  exceeds the bending stiffness), five added modes on the 0.18 mm plate
  (maglev_experiments.repro.hasegawa2006.rig_modes); the sensors see them (the plant has no
  right-half-plane zero: repro.hasegawa2006.holding), and the 5-mode mu law holds the first 10 modes
  on both plates. Not the default of the plant node and the trials: the report's laws (the printed
  weights, Q = I, R = I) lose the loop once (2,2) is in (11.1 Hz at 0.3 mm, 6.65 Hz at 0.18 mm); a
  left-out mode moves the design plant's unstable poles, so eq. (14)'s cover cannot certify it; the
  paper-form LQR with r = 1e-4 does hold it (maglev repro hasegawa2006: single_modes, lqr_gain, effects).
  eddy_damping_n_s_m: eddy currents in the plate under each magnet when its gap changes, estimated for
  a sheet of conductivity sigma = 6e6 S/m (galvanised low-carbon steel), thickness h = 0.3 mm, under a
  pole of radius R = 15 mm (not in the paper: a 30 mm pole) at the 5 mm gap carrying F = 0.93 N per
  magnet: c = sigma h R^2 mu0 F / (8 g^2) = 2.4e-3 N s/m (ring currents of a uniform flux change over
  the pole face). On the modal rates that is c Phi_m^T Phi_m: 0.022 1/s on the heave (10 c / m), 0.012 1/s on
  (2,0), against the 0.30 1/s of (2,0)'s Kelvin-Voigt damping: small, and kept as the estimate it is.
  amplifier_bandwidth_hz: 1 kHz, not in the paper (its DSP drives a "current-supply amplifier" with a
  voltage, eq. 4 treats that voltage as applied to the coils at once). A linear power stage driving the
  0.45 H pair has a voltage bandwidth of some kHz; 1 kHz, the DSP's own sample rate, is the slow end of
  that class, so the table of effects in maglev repro hasegawa2006 shows the most it could matter.
  sensor_filter_hz: 1 kHz, not in the paper: the -3 dB response of an eddy-current displacement sensor
  with its output filter (the class spans about 1 to 20 kHz), again the slow end. Both are first-order
  lags; at the loops' 5-15 Hz they cost under 1 degree of phase each.
parameters:
  gravity_m_s2: 9.81
  density_kg_m3: 7500.0
  thickness_m: 0.3e-3
  length_x_m: 0.8
  length_y_m: 0.6
  youngs_modulus_pa: 2.17e+11
  poisson_ratio: 0.3
  internal_damping_pa_s: 2.49e+8
  eddy_damping_n_s_m: 2.4e-3
  mode_x_index: [0, 1, 0, 1, 0, 2, 2, 1, 3, 3, 2, 0, 4, 1, 3, 4, 2, 4, 0, 3, 1]
  mode_y_index: [0, 0, 1, 1, 2, 0, 1, 2, 0, 1, 2, 3, 0, 3, 2, 1, 3, 2, 4, 3, 4]
  coil_inductance_h: 0.225
  leakage_inductance_h: 0.189
  inductance_gap_m: 5.0e-3
  resistance_ohm: [20.6, 20.6, 20.6, 20.6, 20.6]
  magnet_x_m: [0.2504680898523074, 0.29046808985230743, -0.29046808985230743, -0.2504680898523074,
               -0.29046808985230743, -0.2504680898523074, 0.2504680898523074, 0.29046808985230743, -0.02,
               0.02]
  magnet_y_m: [0.2033938930001736, 0.2033938930001736, 0.2033938930001736, 0.2033938930001736,
               -0.2033938930001736, -0.2033938930001736, -0.2033938930001736, -0.2033938930001736, 0.0, 0.0]
  sensor_x_m: [0.2704680898523074, -0.2704680898523074, -0.2704680898523074, 0.2704680898523074, 0.0]
  sensor_y_m: [0.2033938930001736, 0.2033938930001736, -0.2033938930001736, -0.2033938930001736, 0.0]
  force_x_m: 0.0
  force_y_m: 0.0
  setpoint_gap_m: 5.0e-3
  contact_gap_m: 0.5e-3
  drop_gap_m: 12.0e-3
  sensor_min_m: 0.0
  sensor_max_m: 10.0e-3
  adc_bits: 16
  adc_span_m: 0.02
  dac_bits: 12
  dac_span_v: 60.0
  command_min_v: -30.0
  command_max_v: 30.0
  max_substep_s: 1.0e-4
  amplifier_bandwidth_hz: 1000.0
  sensor_filter_hz: 1000.0
