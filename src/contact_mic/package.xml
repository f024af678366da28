<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>contact_mic</name>
  <version>0.1.0</version>
  <description>Piezo contact-microphone capture node (sounddevice / PortAudio) publishing AudioChunk.</description>
  <maintainer email="maintainers@audio-vla.dev">Audio-VLA maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>audio_vla_core</exec_depend>
  <exec_depend>audio_vla_msgs</exec_depend>
  <exec_depend>piper_driver</exec_depend>  <!-- piper_driver.realtime: SCHED_FIFO with fallback -->
  <exec_depend>diagnostic_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
