<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile for fluidrig's large point clouds (rviz2, rclpy, ros2 bag).
     Use: export FASTDDS_DEFAULT_PROFILES_FILE=$PWD/launch_scripts/fastdds_large_messages.xml
     (the launch file sets it). Same effect as
     FASTDDS_BUILTIN_TRANSPORTS='UDPv4?sockets_size=4194304'. The kernel caps socket
     buffers at net.core.rmem_max / wmem_max: raise them to at least 4 MiB
     (sudo sysctl -w net.core.rmem_max=4194304 net.core.wmem_max=4194304). -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp_large_buffers</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <!-- Loopback only (no DDS traffic leaves the machine): uncomment.
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        -->
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="fluidrig_large_messages" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>shm</transport_id>
          <transport_id>udp_large_buffers</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
