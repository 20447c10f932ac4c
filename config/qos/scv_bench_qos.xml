<?xml version="1.0" encoding="UTF-8" ?>
<!--
  QoS of the supercav-bench DDS bench. Code only names these profiles (scv::dds::profiles); every
  policy lives here.

  Transport: UDPv4 on the loopback interface only, built-in transports (which include shared
  memory) switched off, and data-sharing off on every writer and reader: a process killed with
  SIGKILL can then never leave segments or lock files in /dev/shm. Discovery goes through unicast
  initial peers on 127.0.0.1 (the loopback interface has no MULTICAST flag here), for participant
  ids 0..maxInitialPeersRange-1 of the run's domain.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>scv_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- the supervisor + 4 services + spare participants (tests, faults tool) -->
        <maxInitialPeersRange>12</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="scv_participant">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>scv_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <!-- a vanished participant is dropped after 2 s; services themselves are watched
                 faster, through the heartbeat writer's LIVELINESS lease below -->
            <leaseDuration><sec>2</sec></leaseDuration>
            <leaseAnnouncement><nanosec>500000000</nanosec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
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

    <!-- Bench data (truth, sensor, command, actuator), clock, tick acks and the lockstep topic
         marks (TopicMark: how many samples a writer has published on a data topic after tick k;
         a reader counts samples against it): nothing may be lost or reordered (lockstep runs
         must be byte-identical), so RELIABLE + KEEP_ALL. Samples a communication fault drops or
         delays are dropped or delayed by the writer before DDS sees them. -->
    <data_writer profile_name="scv_reliable_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <allocated_samples>256</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>2</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <!-- answer NACKs at once: lockstep throughput is bounded by repair latency -->
        <initialHeartbeatDelay><nanosec>1000000</nanosec></initialHeartbeatDelay>
        <heartbeatPeriod><nanosec>20000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><nanosec>0</nanosec></nackResponseDelay>
        <nackSupressionDuration><nanosec>0</nanosec></nackSupressionDuration>
      </times>
    </data_writer>
    <data_reader profile_name="scv_reliable_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <allocated_samples>256</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>

    <!-- The four data topics (truth, sensor, command, actuator): as scv_reliable_writer, and they
         offer the DEADLINE that real-time service inputs request (scv_deadline_reader; a writer
         must offer a period no longer than its readers request, or they do not match). Offering
         it costs nothing where nobody requests it (lockstep readers, the recorder). -->
    <data_writer profile_name="scv_data_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <allocated_samples>256</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>2</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><nanosec>20000000</nanosec></period></deadline>
        <!-- LIVELINESS per data writer: MANUAL_BY_TOPIC, asserted by every write and, while the
             writer is silent, by its service's heartbeat thread every 50 ms
             (Participant::assertDataWriterLiveliness), so a killed or stopped (SIGSTOP) writing
             process is reported by its readers within the lease. Not AUTOMATIC: Fast DDS 2.9.1
             never reports a killed AUTOMATIC writer lost (eProsima/Fast-DDS#4373). 200 ms as the
             heartbeats'. -->
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><nanosec>200000000</nanosec></lease_duration>
        </liveliness>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <initialHeartbeatDelay><nanosec>1000000</nanosec></initialHeartbeatDelay>
        <heartbeatPeriod><nanosec>20000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><nanosec>0</nanosec></nackResponseDelay>
        <nackSupressionDuration><nanosec>0</nanosec></nackSupressionDuration>
      </times>
    </data_writer>
    <!-- Real-time service inputs (truth -> sensor-emulator, sensor -> mpc, command -> gateway,
         actuator -> plant): as scv_reliable_reader plus DEADLINE 20 ms = 2.5 bench ticks of 8 ms.
         Every input is published once per tick (T = 8 ms in every scenario here), so one late or
         lost period (jitter up to 1.5 T on a loaded machine) is tolerated and two missing periods
         are reported, like the gateway's 2-period command watchdog. This is the period for the
         shipped 8 ms tick: a service started with its scenario offers and requests 2.5 of its
         scenario's publishing periods instead (tick; command: control period), in code because
         the scenario chooses them (scv/dds/input_deadline.hpp, DataPeriods). Not used in
         lockstep: virtual time pauses between ticks. -->
    <data_reader profile_name="scv_deadline_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <allocated_samples>256</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><nanosec>20000000</nanosec></period></deadline>
        <!-- requests the writers' liveliness (requested lease >= offered, kind <= offered) -->
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><nanosec>200000000</nanosec></lease_duration>
        </liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>

    <!-- Heartbeats (ServiceStatus): AUTOMATIC liveliness with a 200 ms lease, so the supervisor
         learns of a killed service within ~0.2 s even if it misses the waitpid. -->
    <data_writer profile_name="scv_heartbeat_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><nanosec>200000000</nanosec></lease_duration>
          <announcement_period><nanosec>50000000</nanosec></announcement_period>
        </liveliness>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="scv_heartbeat_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><nanosec>200000000</nanosec></lease_duration>
        </liveliness>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>

    <!-- Fault commands and bench events: late joiners get what was already said. -->
    <data_writer profile_name="scv_latched_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>1</sec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <!-- a short heartbeat: `scvbench inject` waits for the acknowledgement of its fault
             command (the default 3 s period would make every injection take up to 3 s) -->
        <heartbeatPeriod><nanosec>50000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><nanosec>0</nanosec></nackResponseDelay>
      </times>
    </data_writer>
    <data_reader profile_name="scv_latched_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
  </profiles>
</dds>
