<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>audio_vla_sim</name>
  <version>0.1.0</version>
  <description>MuJoCo workcell: the Piper on emulated CAN, rendered cameras, collision-triggered contact audio, a simulated scale.</description>
  <maintainer email="maintainers@audio-vla.dev">Audio-VLA maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>audio_vla_core</exec_depend>
  <exec_depend>audio_vla_msgs</exec_depend>
  <exec_depend>piper_driver</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
