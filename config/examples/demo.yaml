# The mvpd demo: no camera, no download. Five synthetic cameras (the rig of synthetic-5cam.yaml)
# film three walking people; the demo MvP model runs on the CPU; poses stream on DDS domain 0.
#
#   mvpd --config config/examples/demo.yaml        # terminal 1
#   mvpctl echo --json                             # terminal 2
#
# The model (models/demo-r18-5view.pth) was trained by the project on this rig's synthetic people
# (scripts/train-demo-model.sh); its accuracy is in docs/performance.md. Compare the stream with
# the ground truth: mvpctl record --config config/examples/demo.yaml --out /tmp/take --frames 30,
# then mvpctl predict --recording /tmp/take ... and mvpctl eval (docs/evaluation.md).
rig:
  name: demo
  units: mm

cameras:
  - {name: cam0, source: {type: synthetic, persons: 3, seed: 7, fps: 10}, calibration: {file: synthetic-5cam.yaml}}
  - {name: cam1, source: {type: synthetic, persons: 3, seed: 7, fps: 10}, calibration: {file: synthetic-5cam.yaml}}
  - {name: cam2, source: {type: synthetic, persons: 3, seed: 7, fps: 10}, calibration: {file: synthetic-5cam.yaml}}
  - {name: cam3, source: {type: synthetic, persons: 3, seed: 7, fps: 10}, calibration: {file: synthetic-5cam.yaml}}
  - {name: cam4, source: {type: synthetic, persons: 3, seed: 7, fps: 10}, calibration: {file: synthetic-5cam.yaml}}

sync:
  tolerance_ms: 5
  ring_size: 2
  ring_policy: latest       # live: inference always takes the newest complete set
  incomplete: partial       # a lost camera: the model runs on the views that still come

inference:
  model_config: models/demo-r18-5view.yaml
  checkpoint: models/demo-r18-5view.pth
  device: cpu
  score_threshold: 0.25      # the demo model scores people and duplicates alike at 0.25-0.35
  threads: 0
  # After the network: each joint moved onto the point where the backbone's heatmaps of three or
  # more views agree (the demo model's joints are ~117 mm off, its heatmap peaks ~2.4 input
  # pixels), then the duplicates that now share a person's joints dropped. Default settings;
  # their figures in docs/performance.md (scripts/eval-demo-model.sh).
  heatmap_refinement: {enabled: true}
  duplicates: {enabled: true}

# Tuned for the demo model (checked by service.DemoTracking.OnePersonPerSyntheticPerson): it
# keeps up with the cameras' 10 fps on a quiet 2-core CPU (2026-12-24; ~3 frame sets/s when it
# was slower, 0.3-1.3 s apart under load). The section was tuned on the network's own output,
# which reported each person about twice above 0.25 (6.3 detections per frame for 3 people, up
# to ~600 mm apart, mean over joints), scoring duplicates like the person. Hence: a wide NMS
# that drops duplicates (fusing them pulled the pose towards the worse ones), a gate that grows
# with walking speed (a person moves ~1.2 m/s, up to 1.5 m between sets), 2 hits to confirm (the
# defaults' 3 is 1 s here), coasting through the model's misses (1.5 s: under load sets come up
# to 1.3 s apart, and a person must survive one missed set; a pose coasting longer is mostly
# > 500 mm off), and a measurement noise matching the model's joint error (~100 mm rather than
# 30). Retuned for the stage-7 model with `mvpctl track` on sequences of seeds 4001-4016
# (docs/experiments.md has the options tried): a track seen in the last 0.35 s takes back a
# detection the NMS dropped when two people walk closer than 600 mm (rescue_s), a track coasts
# at most as long as it was seen (coast_age_ratio), and a quicker Kalman filter (8000 mm/s^2)
# lags less behind turns. The published pose comes from a second, quicker filter
# (output_process_noise_mm_s2: 16000). With the heatmap refinement and the duplicate
# suppression above (3.0 detections per frame, ~65 mm), the same section on those sequences
# keeps IDF1 97.0 %, MOTA 94.1 % (retuning it for them did not pay: docs/experiments.md).
# The appearance cue (each person's bone colours in the images, docs/tracking.md "Appearance")
# keeps ids where poses cannot: on the same tuning sequences IDF1 78.4 -> 97.0 %, MOTA 91.9 ->
# 94.3 %, id switches 3.0 -> 0.1 per 200 frames.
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

service:
  log_level: info
  watchdog_s: 30
  metrics_interval_s: 5
