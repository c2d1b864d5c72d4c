<?xml version="1.0" encoding="UTF-8" ?>
<!-- flatservo transport profile for Fast DDS 2.x (rmw_fastrtps_cpp).
     Fast DDS's default shared-memory segment (512 KiB) is smaller than one 640x480 rgb8 image
     (900 KiB), so images fell back to UDP on loopback (~13 ms). A 64 MiB segment carries them over
     shared memory; UDPv4 stays for discovery and for peers on other hosts.
     Used by every flatservo node unless FASTRTPS_DEFAULT_PROFILES_FILE is already set. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>flatservo_shm</transport_id>
      <type>SHM</type>
      <segment_size>67108864</segment_size>
      <port_queue_capacity>512</port_queue_capacity>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>flatservo_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="flatservo_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>flatservo_shm</transport_id>
        <transport_id>flatservo_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
