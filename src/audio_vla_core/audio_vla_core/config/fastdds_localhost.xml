<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile applied by every Audio-VLA node (unless FASTRTPS_DEFAULT_PROFILES_FILE is set).
  The default shared-memory segment (512 KB) is smaller than one 640x480 rgb8 image, which makes
  best-effort image topics lose a quarter to a third of their frames; a 16 MB segment plus UDPv4
  (for other hosts) delivers every frame. The publisher's participant is the one that needs it.
  Reliable writers heartbeat every 100 ms instead of 3 s, so a sample sent just before its node
  stops (tcr_node's final score) is acknowledged, or repaired, before the writer goes.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>shm_16mb</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>udp4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="audio_vla_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>shm_16mb</transport_id>
          <transport_id>udp4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <data_writer profile_name="audio_vla_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
