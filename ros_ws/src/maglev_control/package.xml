<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>maglev_control</name>
  <version>0.1.0</version>
  <description>Controller laws (PD, LQR, H-infinity, mu), their design and analysis, and the controller node that swaps them at runtime through its controller parameter.</description>
  <maintainer email="maglev@example.org">maglev toolkit developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>maglev_interfaces</exec_depend>
  <exec_depend>maglev_plant</exec_depend>
  <!-- rosdep keys of ros/rosdistro rosdep/python.yaml -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- keys that install from PyPI (pinned in requirements/lock.txt) -->
  <exec_depend>python-control-pip</exec_depend>
  <exec_depend>python-slycot-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
