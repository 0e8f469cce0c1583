<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS profile for one machine: everything over the loopback interface, unicast only.
  Used by the tests, the benchmark and the demo (CYCLONEDDS_URI=file://.../config/dds/loopback.xml).
  Multicast is off, so discovery goes to the peer 127.0.0.1 and probes participant indices
  0..MaxAutoParticipantIndex there; raise it if more than that many participants share a domain.
  See README.md beside this file.
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
