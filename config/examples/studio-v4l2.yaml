# Three USB (V4L2) cameras whose calibration lives in a separate rig file, referenced by camera
# name. Streams poses on DDS domain 7 with reliable delivery.
rig:
  name: studio-v4l2
  units: mm
  axes: z-up

cameras:
  - name: 00_12
    source:
      type: v4l2
      device: /dev/video0
      pixel_format: mjpeg
      fps: 30
      exposure_us: 8000
      gain_db: auto
    calibration: {file: calibrations/ring-3cam.yaml, camera: 00_12}
  - name: 00_06
    source: {type: v4l2, device: /dev/video2, pixel_format: mjpeg, fps: 30}
    calibration: {file: calibrations/ring-3cam.yaml}
  - name: 00_23
    source: {type: v4l2, device: /dev/video4, pixel_format: yuyv, fps: 30}
    calibration: {file: calibrations/ring-3cam.yaml}

sync:
  tolerance_ms: 8
  match: timestamp
  ring_size: 4
  ring_policy: latest

transport:
  domain: 7
  qos:
    reliability: reliable
    history_depth: 4

service:
  log_level: info
  metrics_interval_s: 5
