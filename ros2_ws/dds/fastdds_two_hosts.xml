<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for the two-host deployment (robot PC + GPU inference server), selected with
  FASTRTPS_DEFAULT_PROFILES_FILE (docker/compose.yaml does this). A superset of the profile every
  node applies by itself (audio_vla_core/config/fastdds_localhost.xml):

  - SHM with a 16 MB segment for traffic between processes on the same host (the default 512 KB
    segment is smaller than one 640x480 rgb8 image and loses a quarter to a third of the frames).
    Containers on one host share it only with `ipc: host` (compose sets it).
  - UDPv4 between the hosts, with 4 MB socket buffers: one image is ~0.9 MB, sent as ~15
    datagrams, which the kernel's default ~200 KB receive buffer drops under load. The kernel
    caps the request at net.core.rmem_max / wmem_max: raise those on both hosts (docker/README.md).
  - maxInitialPeersRange 32: with ROS_STATIC_PEERS (unicast discovery, for networks that drop
    multicast) Fast DDS announces itself to this many participant ports per peer; the default 4
    would leave the fifth and later node processes on a host undiscovered.

  - Reliable writers heartbeat every 100 ms, as in the packaged profile.

  Discovery itself is unchanged: multicast on the subnet (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET),
  plus unicast to every address in ROS_STATIC_PEERS. The hosts are kept apart from other robots
  by ROS_DOMAIN_ID, not by this file.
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
        <transport_id>udp4_hosts</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="audio_vla_two_hosts" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>shm_16mb</transport_id>
          <transport_id>udp4_hosts</transport_id>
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
