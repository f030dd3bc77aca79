<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS transports of the graph's processes on one machine (ROS_AUTOMATIC_DISCOVERY_RANGE
  LOCALHOST; each node applies it to itself: push_common.dds_profile). The same two transports Fast DDS builds
  in, shared memory and UDPv4, but:

  - A 16 MiB shared-memory segment per participant instead of 512 KiB. A reader that stops
    (a recorder under SIGSTOP, a hung process) keeps the buffers its port still lists, up to
    the port's 512 descriptors, out of each writer's segment: the sim's images (100 KB each)
    filled 512 KiB in five, after which the sim's samples stopped reaching perception too, and
    episodes waited out their observations (docs/results/experiments/recorder_kill_stalls.md).
    Its pages are taken only as they are written.
  - UDPv4 on the loopback interface only, so nothing leaves the machine (the builtin transports
    would use every interface).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>push_shm</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>push_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="push_localhost" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>push_shm</transport_id>
          <transport_id>push_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
