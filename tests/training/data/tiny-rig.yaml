# Two synthetic cameras (cam0 and cam1 of config/examples/synthetic-5cam.yaml at 160x120), one
# person: the training tests' rig.
rig:
  name: training-tiny
  units: mm
  axes: z-up
cameras:
  - name: cam0
    source: {type: synthetic, persons: 1, seed: 3, fps: 30, width: 160, height: 120}
    calibration:
      width: 160
      height: 120
      K: [[140, 0, 80], [0, 140, 60], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[-0.2955202067, 0.9553364891, 0],
          [0.2461545320, 0.0761445197, -0.9662349396],
          [-0.9230794949, -0.2855419490, -0.2576626506]]
      t: [0, 966.2349396012, 4914.9150594383]
  - name: cam1
    source: {type: synthetic, persons: 1, seed: 3, fps: 30, width: 160, height: 120}
    calibration:
      width: 160
      height: 120
      K: [[140, 0, 80], [0, 140, 60], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[-0.9998997593, 0.0141587922, 0],
          [0.0036481919, 0.2576368223, -0.9662349396],
          [-0.0136807198, -0.9661380835, -0.2576626506]]
      t: [0, 966.2349396012, 4914.9150594383]
