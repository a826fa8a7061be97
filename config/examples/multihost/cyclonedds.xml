<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for the multi-host examples (docs/multihost.md): every node talks on the interface
     named mh0, the veth link scripts/lib/netns.sh gives each host namespace (on real hosts, put
     your camera network's interface name or address here). Discovery is Cyclone's default SPDP
     multicast on that link. Large frame samples are fragmented by Cyclone into datagrams of its
     default size (14720 bytes): 64 KiB datagrams were tried and behind a saturated link no frame
     arrived at all (one lost IP fragment loses the whole datagram), with the default some still
     do (docs/multihost.md). The receive buffer may grow to 8 MB so that a burst of fragments of
     one frame is not dropped by the socket (the kernel's net.core.rmem_max caps it). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="mh0" multicast="true"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Internal>
      <SocketReceiveBufferSize min="default" max="8MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
