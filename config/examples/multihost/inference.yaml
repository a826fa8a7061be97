# The inference node of the multi-host demo (docs/multihost.md): the demo rig of
# config/examples/demo.yaml with its five cameras received over DDS from two capture nodes
# (capture-a.yaml: cam0-cam2, capture-b.yaml: cam3-cam4) instead of grabbed here. Calibrations,
# model, sync, tracking and the pose stream are the demo's; poses go out on DDS as usual:
#   mvpd --config config/examples/multihost/inference.yaml
#   mvpctl echo --json --config config/examples/multihost/inference.yaml
# The camera names here are this rig's (the model's view order); `source.camera` names the camera
# on its capture node (the same names in this demo). Frames of cameras not listed are ignored.
rig:
  name: multihost
  units: mm

cameras:
  - {name: cam0, source: {type: dds, rig: capture-a, camera: cam0}, calibration: {file: ../synthetic-5cam.yaml}}
  - {name: cam1, source: {type: dds, rig: capture-a, camera: cam1}, calibration: {file: ../synthetic-5cam.yaml}}
  - {name: cam2, source: {type: dds, rig: capture-a, camera: cam2}, calibration: {file: ../synthetic-5cam.yaml}}
  - {name: cam3, source: {type: dds, rig: capture-b, camera: cam3}, calibration: {file: ../synthetic-5cam.yaml}}
  - {name: cam4, source: {type: dds, rig: capture-b, camera: cam4}, calibration: {file: ../synthetic-5cam.yaml}}

# Frame sets across hosts by trigger index: the synthetic scenes of the capture nodes count their
# frames on a shared real-time grid, so index k is the same instant on both hosts. Real cameras
# without a common trigger match by timestamp (each capture node's clock offset is estimated and
# applied: docs/multihost.md#clocks).
sync:
  match: trigger
  tolerance_ms: 5
  ring_size: 2
  ring_policy: latest       # live: inference always takes the newest complete set
  incomplete: partial       # a lost camera: the model runs on the views that still come

inference:
  model_config: ../models/demo-r18-5view.yaml
  checkpoint: ../models/demo-r18-5view.pth
  device: cpu
  score_threshold: 0.25     # as config/examples/demo.yaml
  threads: 0
  heatmap_refinement: {enabled: true}   # as config/examples/demo.yaml
  duplicates: {enabled: true}

# As config/examples/demo.yaml (tuned for the demo model; see the comment there).
tracking:
  enabled: true
  nms_distance_mm: 600
  nms_fuse: false
  gate_mm: 700
  gate_growth_mm_per_s: 2500
  rescue_s: 0.35
  confirm_hits: 2
  confirm_window: 2
  coast_s: 1.5
  delete_s: 7.0
  coast_age_ratio: 1.0
  extrapolate_s: 3.0
  kalman: {process_noise_mm_s2: 8000, measurement_noise_mm: 100, initial_velocity_std_mm_s: 800,
           output_process_noise_mm_s2: 16000}
  bones: skeleton
  appearance: {enabled: true, weight_mm: 1000, gate: 0.25, min_bones: 4, window: 20}

transport:
  domain: 0
  qos: {reliability: reliable, history_depth: 8}
  cyclonedds_xml: cyclonedds.xml   # interface mh0 (the namespace link); edit for real hosts

service:
  role: inference
  log_level: info
  watchdog_s: 30
  metrics_interval_s: 2
