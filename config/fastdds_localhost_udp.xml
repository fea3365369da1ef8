<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of the project's processes on one host: UDPv4 on the
  loopback interface only, without the shared-memory transport; the participants find
  each other by unicast on 127.0.0.1. The same reach as ROS_AUTOMATIC_DISCOVERY_RANGE=
  LOCALHOST, which in rmw_fastrtps always adds shared memory: a node killed with SIGKILL
  and restarted could then stay deaf to a publisher for good (eProsima/Fast-DDS#5053).
  hexapod_common.ros.transport selects it (README, "Running the nodes"). Processes that
  use LOCALHOST (ros2 topic, ros2 bag) still talk to these over UDP.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>hexapod_udp_localhost</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      <!-- participants 0..31 of a domain on this host are found (as rmw_fastrtps's LOCALHOST) -->
      <maxInitialPeersRange>32</maxInitialPeersRange>
      <!-- socket buffers of 4 MiB (Linux caps them at net.core.rmem_max / wmem_max): a
           process that falls behind on a busy machine loses fewer datagrams -->
      <sendBufferSize>4194304</sendBufferSize>
      <receiveBufferSize>4194304</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="hexapod_udp_localhost" is_default_profile="true">
    <rtps>
      <builtin>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
      <userTransports><transport_id>hexapod_udp_localhost</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <!-- A reliable writer announces what it sent every 0.1 s (Fast DDS: 3 s), so a lost
       datagram is sent again within about that, not seconds later -->
  <data_writer profile_name="hexapod_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
