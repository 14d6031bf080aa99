<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>maglev_experiments</name>
  <version>0.1.0</version>
  <description>Experiment protocols (harmonic, sweep, impulse, step), the experiment and recorder nodes, bag analysis, periodic-orbit analysis and the maglev command-line tool.</description>
  <maintainer email="maglev@example.org">maglev toolkit developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>maglev_interfaces</exec_depend>
  <exec_depend>maglev_plant</exec_depend>
  <exec_depend>maglev_control</exec_depend>
  <!-- rosdep keys of ros/rosdistro rosdep/python.yaml -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-argcomplete</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-websockets</exec_depend>
  <!-- keys that install from PyPI (pinned in requirements/lock.txt) -->
  <exec_depend>python-control-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
