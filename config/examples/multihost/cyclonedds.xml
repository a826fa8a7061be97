<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for the multi-host examples (docs/multihost.md): every node talks on the interface
     named mh0, the veth link scripts/lib/netns.sh gives each host namespace (on real hosts, put
     your camera network's interface name or address here). Discovery is Cyclone's default SPDP
     multicast on that link; large frame samples are fragmented by Cyclone (up to 64 KiB UDP
     datagrams) and the receive buffer is raised so a burst of fragments of one 640x480 frame is
     not dropped by the socket. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="mh0" multicast="true"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Internal>
      <SocketReceiveBufferSize min="default" max="8MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
