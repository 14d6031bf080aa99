<?xml version="1.0"?>
<!-- The rig (rig.launch.xml) with the experiment node, whose action runs the protocols, and the recorder,
     which writes every topic of the domain to an MCAP bag at bag_dir (a directory that must not exist).
     ros2 launch maglev_experiments experiment.launch.xml bag_dir:=/tmp/run1
     then: maglev experiment harmonic ... (or any client of the experiment action). -->
<launch>
  <arg name="model" default="ball_inoue" description="plant model: ball_inoue | ball_hata | plate_hasegawa"/>
  <arg name="params" default="" description="parameter set name or YAML path ('' = the model's default set)"/>
  <arg name="controller" default="pd" description="initial control law: pd | lqr | hinf | mu"/>
  <arg name="rate_hz" default="1000.0" description="sample rate of plant and controller, Hz"/>
  <arg name="mode" default="lockstep" description="lockstep | realtime"/>
  <arg name="namespace" default="" description="namespace of every node and topic ('' = none)"/>
  <arg name="bag_dir" description="bag directory the recorder creates (must not exist)"/>

  <include file="$(find-pkg-share maglev_experiments)/launch/rig.launch.xml">
    <arg name="model" value="$(var model)"/>
    <arg name="params" value="$(var params)"/>
    <arg name="controller" value="$(var controller)"/>
    <arg name="rate_hz" value="$(var rate_hz)"/>
    <arg name="mode" value="$(var mode)"/>
    <arg name="namespace" value="$(var namespace)"/>
  </include>
  <node pkg="maglev_experiments" exec="experiment" name="maglev_experiment" namespace="$(var namespace)"
        output="screen"/>
  <node pkg="maglev_experiments" exec="recorder" name="maglev_recorder" namespace="$(var namespace)" output="screen">
    <param name="bag_dir" value="$(var bag_dir)"/>
  </node>
</launch>
