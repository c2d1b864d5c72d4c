<?xml version="1.0" encoding="UTF-8" ?>
<!-- flatservo transport profile for Fast DDS 2.x (rmw_fastrtps_cpp).
     Fast DDS's default shared-memory segment (512 KiB) is smaller than one 640x480 rgb8 image
     (900 KiB), so images fell back to UDP on loopback (~13 ms). A 64 MiB segment carries them over
     shared memory; UDPv4 stays for discovery and for peers on other hosts.
     maxInitialPeersRange 32 (default 4): with localhost-only discovery the initial peers are the
     well-known ports of participant ids 0..range on 127.0.0.1; a graph has 6+ processes (plus bag
     play, topic tools), so the default left late participants to be found only through others.
     It did not remove every start-up failure: a pair (ibvs -> recorder) still went unmatched once
     in a fresh-clone run; run_graph retries such a start (scripts/run_graph.py, START_ATTEMPTS).
     leaseDuration 60 s (default 20 s): a participant that is paused (SIGSTOP, a debugger, a swapped-out
     process) for 20 s was dropped by its peers, which then freed the samples it had not acknowledged:
     a recorder paused for 20 s lost 3159 of 4001 odometry messages. With 60 s a pause of up to ~55 s
     costs nothing; a process that died is noticed after 60 s (run_graph notices a dead node at once).
     heartbeatPeriod 100 ms (default 3 s): a reliable writer learns that its readers have everything
     only from their answer to a heartbeat; at the end of a run every node waits for that
     (ros_common.deliver) -- with 3 s it waited 2.7 s, with 100 ms about 0.1 s. The extra
     heartbeats are 10 small messages a second per writer.
     Used by every flatservo node unless FASTRTPS_DEFAULT_PROFILES_FILE is already set. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>flatservo_shm</transport_id>
      <type>SHM</type>
      <segment_size>67108864</segment_size>
      <port_queue_capacity>512</port_queue_capacity>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>flatservo_udp</transport_id>
      <type>UDPv4</type>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="flatservo_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>60</sec></leaseDuration>
          <leaseAnnouncement><sec>3</sec></leaseAnnouncement>
        </discovery_config>
      </builtin>
      <userTransports>
        <transport_id>flatservo_shm</transport_id>
        <transport_id>flatservo_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="flatservo_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
