# inoue2004_theory: Inoue et al. 2004, the theory's parameters; the PD of eq. (8) at 1 kHz.
# The plant and controller nodes of this parameter set, in any namespace (the /** wildcard):
#   ros2 run maglev_plant plant --ros-args --params-file <share>/maglev_plant/config/inoue2004_theory.yaml
#   ros2 run maglev_control controller --ros-args --params-file <share>/maglev_plant/config/inoue2004_theory.yaml
# (<share>: ros2 pkg prefix maglev_plant, then share). Values are SI; see maglev param list.
/**/maglev_plant:
  ros__parameters:
    model: ball_inoue
    params: inoue2004_theory
    rate_hz: 1000.0
/**/maglev_controller:
  ros__parameters:
    model: ball_inoue
    params: inoue2004_theory
    rate_hz: 1000.0
    controller: pd
