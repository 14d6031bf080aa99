model: plate_hasegawa
name: hasegawa2006
source: "Hasegawa, Nakamura, Oshinoya, Ishibashi, Kasuya 2006 (thin steel plate, mu-synthesis), eqs. (1)-(8), Table 1"
notes: >
  Printed (Table 1): m = 1.08 kg (= rho h L_x L_y at h = 0.3 mm on the 0.8 x 0.6 m plate), Z0 = 5.00 mm,
  rho = 7.50e3 kg/m^3, E = 217 GPa, nu = 0.30, C = 2.49e8 N s/m^2, L_z = 0.225 H, L_leak = 0.189 H,
  R1..R5 = 20.6 ohm, F1..F4 = 1.85 N, F5 = 3.21 N, I1..I4 = 0.51 A, I5 = 0.67 A (F and R per pair, L per
  magnet: the pair inductance at Z0 is 2 L_z = 0.45 H, eq. 4). Leff = (L_z - L_leak) Z0 = 1.8e-4 H m, so
  a pair at 5 mm pulls Leff (I / Z0)^2: 1.87 N at 0.51 A, 3.23 N at 0.67 A (the printed K = 3.60e-2 "H m"
  is Leff / Z0 = L_z - L_leak in H). thickness_m: 0.3 mm design plate (0.18 mm is the test plate;
  0.1..0.5 mm accepted). g = 9.81 m/s^2 (4 x 1.85 + 3.21 = 10.61 N = 1.08 kg x 9.82 m/s^2).
  Modes: (0,0) heave, (1,0) pitch, (0,1) roll, (1,1) twist (the lowest elastic plate mode, 2.30 Hz at
  0.3 mm; needed so 5 sensors see 5 independent modes), (0,2) first elastic free-free mode across the
  width (4.83 Hz), as the paper's "rigid modes plus the first elastic mode in y" (section 4).
  Magnet positions (the figure did not survive) are chosen, not printed: three frames along x at
  y = -b, 0, +b; pairs 1..4 on the side frames at (+a, +b), (-a, +b), (-a, -b), (+a, -b), pair 5 at the
  centre; the two magnets of a pair sit at x = x_c -+ 0.02 m (a 40 mm pair pitch along the frame) with
  the sensor at the pair midpoint (x_c, y_c). b = 0.203394 m solves 4 F1 Y2(b / L_y) + F5 Y2(0) = 0 (zero
  static load on the (0,2) mode) and a = 0.270468 m solves 2 F1 (X2((a - d) / L_x) + X2((a + d) / L_x)) +
  F5 X2(d / L_x) = 0 (zero static load on the (2,0) mode, if selected), with X2 = Y2 the first elastic
  free-free beam function and F5 / F1 = 3.21 / 1.85 from Table 1; pitch, roll and twist loads vanish
  by symmetry, so the 5-mm equilibrium is flat (all ten magnet gaps 5 mm) and reproduces F1, F5.
  Built by maglev_plant.models.plate_layout.frame_layout(pair_pitch_m). The pitch is the one free
  choice, and it decides whether the rig's many-mode plate can be held at all: a pair's one current and
  its one sensor between the magnets neither see nor resist the plate rotating under the pair, which the
  magnets pull on with a stiffness ~ 2 F d^2 / g. At a 100 mm pitch (earlier releases) the rig plate
  (hasegawa2006_rig) then has a right-half-plane transmission zero beside its unstable poles (16.2 vs
  13.3 rad/s at 0.3 mm, 26.0 vs 26.0 rad/s at 0.18 mm), which bounds every law's sensitivity peak far
  above any usable value; at 60 mm there is one on the 0.18 mm plate, at 50 mm one on the 0.15 mm plate
  (the thin end of the design's uncertainty range), at 45 and 40 mm none from 0.15 to 0.3 mm. The paper
  levitated both plates, so its pairs were that close or closer: 40 mm, with a 5 mm margin on the widest
  such pitch (maglev_experiments.repro.hasegawa2006.holding).
  The paper's model has no eddy-current drag (eddy_damping_n_s_m = 0), an ideal voltage source for each
  pair (eq. 4: amplifier_bandwidth_hz = 0) and ideal gap sensors (eq. 8: sensor_filter_hz = 0); the rig
  plant hasegawa2006_rig has all three.
  Assumed (not in the paper): the external force acts at the plate centre; contact at a magnet gap of
  0.5 mm (the force law is singular at 0); a catcher at 12 mm; eddy-current sensors 0..10 mm on a
  16-bit ADC of 20 mm span (0.305 um per count); a +-30 V amplifier (the equilibrium needs 10.4 and
  13.8 V) behind a 12-bit DAC of 60 V span. max_substep_s = 100 us keeps the per-sample (1 ms) gap
  error against DOP853 below 1e-10 m (measured 2e-13 m within +-1 mm, 9e-12 m at a 0.9 mm magnet
  gap; tests/maglev_plant/test_plate_dynamics.py).
parameters:
  gravity_m_s2: 9.81
  density_kg_m3: 7500.0
  thickness_m: 0.3e-3
  length_x_m: 0.8
  length_y_m: 0.6
  youngs_modulus_pa: 2.17e+11
  poisson_ratio: 0.3
  internal_damping_pa_s: 2.49e+8
  eddy_damping_n_s_m: 0.0
  mode_x_index: [0, 1, 0, 1, 0]
  mode_y_index: [0, 0, 1, 1, 2]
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
  amplifier_bandwidth_hz: 0.0
  sensor_filter_hz: 0.0
