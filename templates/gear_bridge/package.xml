<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gear_bridge</name>
  <version>0.1.0</version>
  <description>
    Hardware bridge of a landing-gear rig for gear_hil: a managed (lifecycle) node speaking
    gear_hil's interface contract, with the rig's driver behind a small interface
    (a template: copy it, rename it, fill in the driver).
  </description>
  <maintainer email="maintainers@gear-hil.invalid">gear_hil maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- The contract (topics, QoS, CDR codec), the command guard, the real-time loop. -->
  <exec_depend>gear_hil</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
