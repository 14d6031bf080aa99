# hasegawa2006: Hasegawa et al. 2006, the paper's 5-mode plate; LQR (a mu file: controller:=mu, mu.controller_file:=...).
# The plant and controller nodes of this parameter set, in any namespace (the /** wildcard):
#   ros2 run maglev_plant plant --ros-args --params-file <share>/maglev_plant/config/hasegawa2006.yaml
#   ros2 run maglev_control controller --ros-args --params-file <share>/maglev_plant/config/hasegawa2006.yaml
# (<share>: ros2 pkg prefix maglev_plant, then share). Values are SI; see maglev param list.
/**/maglev_plant:
  ros__parameters:
    model: plate_hasegawa
    params: hasegawa2006
    rate_hz: 1000.0
/**/maglev_controller:
  ros__parameters:
    model: plate_hasegawa
    params: hasegawa2006
    rate_hz: 1000.0
    controller: lqr
