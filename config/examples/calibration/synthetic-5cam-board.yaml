# The cameras of ../synthetic-5cam.yaml (same calibrations) showing a ChArUco board instead of
# people: the calibration recording of docs/calibration.md's first walkthrough.
#   mvpctl record --config config/examples/calibration/synthetic-5cam-board.yaml --out /tmp/board5 --frames 600
#   mvpctl calib solve --recording /tmp/board5 --board config/examples/calibration/board-large.yaml \
#       --config config/examples/synthetic-5cam.yaml -o /tmp/synthetic-5cam-solved.yaml
rig:
  name: synthetic-5cam-board
  units: mm
  axes: z-up

cameras:
  - name: cam0
    source:
      type: synthetic
      scene: charuco
      board: board-large.yaml
      floor_frames: 30
      seed: 7
      fps: 10
      width: 640
      height: 480
    calibration:
      width: 640
      height: 480
      K: [[560, 0, 320], [0, 560, 240], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[-0.2955202067, 0.9553364891, 0],
          [0.2461545320, 0.0761445197, -0.9662349396],
          [-0.9230794949, -0.2855419490, -0.2576626506]]
      t: [0, 966.2349396012, 4914.9150594383]
  - name: cam1
    source:
      type: synthetic
      scene: charuco
      board: board-large.yaml
      floor_frames: 30
      seed: 7
      fps: 10
      width: 640
      height: 480
    calibration:
      width: 640
      height: 480
      K: [[560, 0, 320], [0, 560, 240], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[-0.9998997593, 0.0141587922, 0],
          [0.0036481919, 0.2576368223, -0.9662349396],
          [-0.0136807198, -0.9661380835, -0.2576626506]]
      t: [0, 966.2349396012, 4914.9150594383]
  - name: cam2
    source:
      type: synthetic
      scene: charuco
      board: board-large.yaml
      floor_frames: 30
      seed: 7
      fps: 10
      width: 640
      height: 480
    calibration:
      width: 640
      height: 480
      K: [[560, 0, 320], [0, 560, 240], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[-0.3224518299, -0.9465858743, 0],
          [-0.2438998253, 0.0830837932, -0.9662349396],
          [0.9146243451, -0.3115642244, -0.2576626506]]
      t: [0, 966.2349396012, 4914.9150594383]
  - name: cam3
    source:
      type: synthetic
      scene: charuco
      board: board-large.yaml
      floor_frames: 30
      seed: 7
      fps: 10
      width: 640
      height: 480
    calibration:
      width: 640
      height: 480
      K: [[560, 0, 320], [0, 560, 240], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[0.8006135687, -0.5991810358, 0],
          [-0.1543865739, -0.2062882142, -0.9662349396],
          [0.5789496520, 0.7735808032, -0.2576626506]]
      t: [0, 966.2349396012, 4914.9150594383]
  - name: cam4
    source:
      type: synthetic
      scene: charuco
      board: board-large.yaml
      floor_frames: 30
      seed: 7
      fps: 10
      width: 640
      height: 480
    calibration:
      width: 640
      height: 480
      K: [[560, 0, 320], [0, 560, 240], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[0.8172582272, 0.5762716287, 0],
          [0.1484836753, -0.2105769210, -0.9662349396],
          [-0.5568137824, 0.7896634538, -0.2576626506]]
      t: [0, 966.2349396012, 4914.9150594383]

sync:
  tolerance_ms: 5
  match: timestamp
  use_device_timestamps: false
  max_wait_ms: 100
  ring_size: 4
  ring_policy: latest
