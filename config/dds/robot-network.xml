<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS profile for the robot's network: the controller PC and the robot's onboard PC on a
  dedicated wired link, unicast only. Edit the three marked values for the installation
  (interface name, the two addresses); everything else follows README.md in this folder.

  Use on both machines:
    export CYCLONEDDS_URI=file:///path/to/mcpc/config/dds/robot-network.xml
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <Interfaces>
        <!-- EDIT: the interface on the robot link (same name on both PCs or one file each). -->
        <NetworkInterface name="eth1"/>
      </Interfaces>
      <!-- Multicast off: discovery goes to the peers below, nothing leaves for other hosts. -->
      <AllowMulticast>false</AllowMulticast>
      <!-- Control messages are well under one Ethernet frame; no fragmentation, no jumbo frames. -->
      <MaxMessageSize>1400B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <!-- EDIT: controller PC and robot PC. -->
        <Peer address="192.168.10.1"/>
        <Peer address="192.168.10.2"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- Room for bursts after a stall (needs net.core.rmem_max >= this, see README.md). -->
      <SocketReceiveBufferSize min="4MB"/>
    </Internal>
    <Threads>
      <!-- Cyclone's receive and timed-event threads at real-time priority below the bridge's
           servo (80) and receive (79) threads; needs CAP_SYS_NICE or an rtprio limit. Threads not
           named here (the per-socket receive threads) are created by the thread that creates
           the domain and inherit its scheduling: the bridge with realtime_priority 80 runs that
           step at 77. -->
      <Thread name="recv">
        <Scheduling>
          <Class>realtime</Class>
          <Priority>75</Priority>
        </Scheduling>
      </Thread>
      <Thread name="tev">
        <Scheduling>
          <Class>realtime</Class>
          <Priority>74</Priority>
        </Scheduling>
      </Thread>
    </Threads>
  </Domain>
</CycloneDDS>
