# Two GigE Vision cameras fired together by a hardware trigger line, calibrated inline (metres).
rig:
  name: gige-triggered
  units: m

cameras:
  - name: left
    source:
      type: gige
      address: 192.0.2.10     # documentation address; replace with your camera's
      pixel_format: bayer_rg8
      fps: 50
      exposure_us: 4000
      gain_db: 3
      trigger: hardware
      trigger_line: Line0
      packet_size: 8192
      buffers: 8
    calibration:
      width: 1920
      height: 1200
      K: [[1650, 0, 960], [0, 1650, 600], [0, 0, 1]]
      dist: [-0.11, 0.05, 0.0, 0.0, 0.0]
      R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
      t: [0.5, 1.2, 4.0]
  - name: right
    source:
      type: gige
      serial: "GV-000123"
      pixel_format: bayer_rg8
      fps: 50
      trigger: hardware
    calibration:
      width: 1920
      height: 1200
      K: [[1650, 0, 960], [0, 1650, 600], [0, 0, 1]]
      dist: [-0.11, 0.05, 0.0, 0.0]
      R: [[0, 1, 0], [0, 0, -1], [-1, 0, 0]]
      t: [-0.5, 1.2, 4.0]

sync:
  match: trigger
  ring_policy: latest

transport:
  topics:
    poses: lab/poses
    skeleton: lab/skeleton
    status: lab/status
  ros2_compatible: true
  qos: {reliability: best-effort, history_depth: 1, deadline_ms: 100}
