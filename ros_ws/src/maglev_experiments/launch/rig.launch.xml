<?xml version="1.0"?>
<!-- The rig: the plant node and the controller node, in lock-step (or on the wall clock).
     ros2 launch maglev_experiments rig.launch.xml model:=plate_hasegawa params:=hasegawa2006 controller:=lqr
     Both nodes take the same model, parameter set and rate (the controller designs its laws for them). -->
<launch>
  <arg name="model" default="ball_inoue" description="plant model: ball_inoue | ball_hata | plate_hasegawa"/>
  <arg name="params" default="" description="parameter set name or YAML path ('' = the model's default set)"/>
  <arg name="controller" default="pd" description="initial control law: pd | lqr | hinf | mu"/>
  <arg name="rate_hz" default="1000.0" description="sample rate of plant and controller, Hz"/>
  <arg name="mode" default="lockstep" description="lockstep (deterministic, as fast as the graph goes) | realtime"/>
  <arg name="namespace" default="" description="namespace of the rig's nodes and topics ('' = none)"/>
  <arg name="duration_s" default="0.0" description="simulated time after which the plant stops, s (0 = never)"/>

  <node pkg="maglev_plant" exec="plant" name="maglev_plant" namespace="$(var namespace)" output="screen">
    <param name="model" value="$(var model)"/>
    <param name="params" value="$(var params)"/>
    <param name="rate_hz" value="$(var rate_hz)"/>
    <param name="mode" value="$(var mode)"/>
    <param name="duration_s" value="$(var duration_s)"/>
  </node>
  <node pkg="maglev_control" exec="controller" name="maglev_controller" namespace="$(var namespace)" output="screen">
    <param name="model" value="$(var model)"/>
    <param name="params" value="$(var params)"/>
    <param name="rate_hz" value="$(var rate_hz)"/>
    <param name="controller" value="$(var controller)"/>
  </node>
</launch>
