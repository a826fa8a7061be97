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

inference:
  model_config: models/demo-r18-5view.yaml
  checkpoint: models/demo-r18-5view.pth
  device: cpu
  score_threshold: 0.3       # the demo model scores its duplicates up to ~0.3 (docs/performance.md)
  threads: 0

transport:
  domain: 0
  qos: {reliability: reliable, history_depth: 8}

service:
  log_level: info
  watchdog_s: 30
  metrics_interval_s: 5
