# hata1998: Hata 1998, the voltage-driven ball; 10 kHz as the thesis's DSP (70-130 us); the PD with current feedback (a mu file: controller:=mu, mu.controller_file:=...).
# The plant and controller nodes of this parameter set, in any namespace (the /** wildcard):
#   ros2 run maglev_plant plant --ros-args --params-file <share>/maglev_plant/config/hata1998.yaml
#   ros2 run maglev_control controller --ros-args --params-file <share>/maglev_plant/config/hata1998.yaml
# (<share>: ros2 pkg prefix maglev_plant, then share). Values are SI; see maglev param list.
/**/maglev_plant:
  ros__parameters:
    model: ball_hata
    params: hata1998
    rate_hz: 10000.0
/**/maglev_controller:
  ros__parameters:
    model: ball_hata
    params: hata1998
    rate_hz: 10000.0
    controller: pd
