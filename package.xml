<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gear_hil</name>
  <version>0.1.0</version>
  <description>
    Hardware-in-the-loop stack for active aircraft landing gear: a 6-DOF taxiing airframe
    (Sivakumar and Haran, 2015), runway roughness excitation, servo-valve active struts and
    one PID controller per gear, with an offline simulator and MCAP tooling.
  </description>
  <maintainer email="maintainers@gear-hil.invalid">gear_hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- The MCAP recorder and reader. rosdistro's rosdep/python.yaml has a key for
       mcap-ros2-support (installed with pip) but none for mcap, zstandard or lz4 (checked
       2026-12-25): mcap-ros2-support requires mcap, which requires zstandard and lz4, so
       this one key brings all four (README.md, "Install"). -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- The live view (gear-hil run with its live option) needs foxglove-sdk (pip install
       foxglove-sdk, or the live extra):
       rosdistro has no rosdep key for it (checked 2026-12-25), so it is not declared. -->
  <!-- launch/gear_hil.launch.py (ros2 launch gear_hil gear_hil.launch.py) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
