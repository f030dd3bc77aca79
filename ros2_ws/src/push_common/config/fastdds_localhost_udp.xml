<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS transport of a process that only reads the graph (a recorder) on one machine:
  UDPv4 on the loopback interface only, no shared memory (push_common.dds_profile:
  recorder_profile_variables, which also sets ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT:
  on LOCALHOST range rmw_fastrtps adds a shared-memory transport to every participant).

  Why no shared memory: a reader's shared-memory port has a mutex in shared memory that
  its listener thread takes around each message it takes. A recorder stopped while it
  holds it (SIGSTOP, a hung process) blocks every writer that sends to it, a second per
  lock, until Fast DDS's port watchdog drops the port: stalls of 2.4-2.8 s of the whole
  graph in 4 of 165 stop-soak episodes (docs/results/experiments/fewer_wakes.md). A UDP
  reader that does not run only lets its socket buffer fill.

  Discovery by unicast to 127.0.0.1 (participant ids 0-31, as rmw's LOCALHOST range
  does) and on loopback multicast where the kernel allows it; nothing leaves the machine
  (tests/ros/test_dds_stays_local.py).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>push_udp_loopback_only</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="push_localhost_reader" is_default_profile="true">
      <rtps>
        <builtin>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>push_udp_loopback_only</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
