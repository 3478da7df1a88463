<?xml version="1.0" encoding="UTF-8"?>
<!--
  glocal's Fast DDS profiles. The participant profile is LOOPBACK ONLY: the built-in transports
  (which discover on every interface with multicast on the external one) are off; shared memory
  carries same-host traffic and UDPv4 is whitelisted to 127.0.0.1 with unicast discovery.
  Deployment profiles for real networks live in separate files and are opted into explicitly.
  Endpoint resource limits (history depth) are set per endpoint in code.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- 64 MiB segment: room for every 4 MiB sample in flight across a participant's
           writers (streaming 3+ 4 MB batches through 32 MiB collapses to ~30 ms per batch); the
           512 KiB default makes 4 MB messages slower than UDP. -->
      <transport_descriptor>
        <transport_id>glocal_shm</transport_id>
        <type>SHM</type>
        <segment_size>67108864</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>glocal_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <!-- Unicast discovery probes only participant ids below this; the default (4) silently
             splits graphs of more than four participants per host and domain. -->
        <maxInitialPeersRange>48</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="glocal_loopback">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>glocal_shm</transport_id>
          <transport_id>glocal_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <!-- A crashed peer must be unmatched quickly: until then reliable writers wait for
               its acknowledgments (a restarted component would find its upstream blocked).
               5 s stays well below Write()'s retry time and survives a loaded machine. -->
          <discovery_config>
            <leaseDuration><sec>5</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>

    <!-- Data streams between components: every sample matters. KEEP_ALL + reliable; Write()
         retries a write that Fast DDS 2.9.1 refuses on a full VOLATILE KEEP_ALL history.
         A short heartbeat period and zero response delay make acknowledgments (which the
         lockstep barrier waits for) arrive within milliseconds instead of ~3 s: a sample that
         is not shared in memory is acknowledged after the writer's next heartbeat, so the
         period is what a step waits for its scan and command (5 ms: 5.3 ms median; 1 ms:
         1.6 ms, maze moderate seed 2). -->
    <data_writer profile_name="glocal_stream">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>1000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="glocal_stream">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- glocal_stream without data-sharing: the sample is copied through the SHM transport.
         Fast DDS 2.9's data-sharing reader can spin forever on a payload it does not take
         (fixed upstream in eProsima/Fast-DDS#6490), and deleting that reader then hangs: seen in
         the wire round-trip test, whose readers often match a writer that has already written.
         For endpoints that gain nothing from zero-copy. -->
    <data_writer profile_name="glocal_stream_copy">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>1000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="glocal_stream_copy">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Latest-value state (clock ticks, member status, submap poses): late joiners get the
         last sample. TRANSIENT_LOCAL also avoids the data-sharing + VOLATILE start-up loss. -->
    <data_writer profile_name="glocal_state">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>1000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="glocal_state">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>

    <!-- Views for external tools (RViz 2, Foxglove, ros2 topic echo): best effort, so a slow
         or stuck tool can never hold up the lockstep barrier. -->
    <data_writer profile_name="glocal_view">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="glocal_view">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_reader>
  </profiles>
</dds>
