# Capture node a of the multi-host demo (docs/multihost.md): three of the demo's five synthetic
# cameras (cam0-cam2 of config/examples/demo.yaml), grabbed here and published on the DDS
# topic mvpd/frames (keyed by rig and camera) for the inference node (inference.yaml). No model.
# scripts/multihost-demo.sh runs it in its own network namespace:
#   mvpd --config config/examples/multihost/capture-a.yaml
# The calibrations are not used here (the inference node has its own); the loader wants one per
# camera.
rig:
  name: capture-a
  units: mm

cameras:
  - {name: cam0, source: {type: synthetic, persons: 3, seed: 7, fps: 10}, calibration: {file: ../synthetic-5cam.yaml}}
  - {name: cam1, source: {type: synthetic, persons: 3, seed: 7, fps: 10}, calibration: {file: ../synthetic-5cam.yaml}}
  - {name: cam2, source: {type: synthetic, persons: 3, seed: 7, fps: 10}, calibration: {file: ../synthetic-5cam.yaml}}

sync:
  tolerance_ms: 5
  ring_size: 2
  ring_policy: latest

transport:
  domain: 0
  cyclonedds_xml: cyclonedds.xml   # interface mh0 (the namespace link); edit for real hosts

service:
  role: capture
  # jpeg: far less bandwidth, lossy; raw: lossless (the inference node sees exactly the pixels
  # a single-host daemon would). Measured figures: docs/multihost.md#bandwidth-and-latency.
  frames: {encoding: jpeg, jpeg_quality: 90}
  log_level: info
  watchdog_s: 30
  metrics_interval_s: 2
