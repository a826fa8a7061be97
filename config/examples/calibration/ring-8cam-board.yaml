# Eight cameras on a 3.2 m ring at 1280x720 with barrel distortion (no other example has this
# layout): the rig of docs/calibration.md's second walkthrough. Its sources show the ChArUco
# board of board-7x5.yaml waved through the volume (synthetic scene charuco), so
#   mvpctl record --config config/examples/calibration/ring-8cam-board.yaml --out /tmp/ring --frames 500
#   mvpctl calib solve --recording /tmp/ring --board config/examples/calibration/board-7x5.yaml -o /tmp/ring.yaml
# recovers the calibrations below. 2 fps: eight 1280x720 cameras at 10 fps are more than a
# 2-core machine renders and encodes (PNG) in real time; the board moves per frame, not per second.
rig:
  name: ring-8cam
  units: mm
  axes: z-up

cameras:
  - name: cam0
    source:
      type: synthetic
      scene: charuco
      board: board-7x5.yaml
      seed: 3
      fps: 2
      width: 1280
      height: 720
      pixel_format: rgb24
    calibration:
      width: 1280
      height: 720
      K: [[1067.4741279241, 0, 636.7325441962], [0, 1068.541602052, 358.7576374625], [0, 0, 1]]
      dist: [-0.2203601755, 0.0364172158, -3.36553e-05, -0.0004138366, -0.014857095]
      R: [[0.0689771392, 0.9976182407, -0.0],
          [0.3905854551, -0.0270057886, -0.9201704677],
          [-0.9179788432, 0.0634707265, -0.3915179566]]
      t: [-110.1427495953, 951.6110282033, 3880.4513224001]
  - name: cam1
    source:
      type: synthetic
      scene: charuco
      board: board-7x5.yaml
      seed: 3
      fps: 2
      width: 1280
      height: 720
      pixel_format: rgb24
    calibration:
      width: 1280
      height: 720
      K: [[913.9801262896, 0, 642.727085553], [0, 914.8941064158, 362.0854459212], [0, 0, 1]]
      dist: [-0.1765027157, 0.0846813828, -0.0005596702, -0.0002057806, -0.0143075872]
      R: [[-0.6862150522, 0.7273987229, 0.0],
          [0.2369148648, 0.223501281, -0.9454726459],
          [-0.6877355952, -0.6487975611, -0.3257015133]]
      t: [108.5497897028, 922.6177229579, 3700.4310712156]
  - name: cam2
    source:
      type: synthetic
      scene: charuco
      board: board-7x5.yaml
      seed: 3
      fps: 2
      width: 1280
      height: 720
      pixel_format: rgb24
    calibration:
      width: 1280
      height: 720
      K: [[1004.1819861018, 0, 638.5679958648], [0, 1005.1861680879, 362.1466133514], [0, 0, 1]]
      dist: [-0.2443104023, 0.0380392279, -0.000273137, -0.0006462265, -0.0126832017]
      R: [[-0.9941421734, 0.1080802439, 0.0],
          [0.03390383, 0.3118537302, -0.9495250293],
          [-0.1026248967, -0.9439628763, -0.3136912793]]
      t: [-37.2733604153, 964.2620659279, 3688.4372785427]
  - name: cam3
    source:
      type: synthetic
      scene: charuco
      board: board-7x5.yaml
      seed: 3
      fps: 2
      width: 1280
      height: 720
      pixel_format: rgb24
    calibration:
      width: 1280
      height: 720
      K: [[1089.0239776665, 0, 646.6030427565], [0, 1090.1130016441, 369.7754719735], [0, 0, 1]]
      dist: [-0.2609956625, 0.0525013053, 3.6064e-06, 0.0003955575, -0.013779381]
      R: [[-0.7170189364, -0.6970536886, 0.0],
          [-0.2449255575, 0.2519407983, -0.9362357104],
          [0.6526065554, -0.6712987333, -0.3513725865]]
      t: [-19.6923320279, 1017.3575720936, 3799.695877303]
  - name: cam4
    source:
      type: synthetic
      scene: charuco
      board: board-7x5.yaml
      seed: 3
      fps: 2
      width: 1280
      height: 720
      pixel_format: rgb24
    calibration:
      width: 1280
      height: 720
      K: [[991.2569849411, 0, 646.1257214528], [0, 992.2482419261, 354.8363997316], [0, 0, 1]]
      dist: [-0.1791215229, 0.0354087707, 0.0001776671, -6.55398e-05, -0.0173029156]
      R: [[-0.0088284264, -0.9999610287, 0.0],
          [-0.3297009407, 0.0029108539, -0.9440809375],
          [0.9440441455, -0.008334749, -0.3297137901]]
      t: [3.8099310333, 937.3652069271, 3716.9058577685]
  - name: cam5
    source:
      type: synthetic
      scene: charuco
      board: board-7x5.yaml
      seed: 3
      fps: 2
      width: 1280
      height: 720
      pixel_format: rgb24
    calibration:
      width: 1280
      height: 720
      K: [[972.1955996276, 0, 627.0957218974], [0, 973.1677952272, 364.3136593972], [0, 0, 1]]
      dist: [-0.2289706229, 0.0469082174, 0.0006261847, 0.0001617797, -0.0068265329]
      R: [[0.6732449228, -0.739419552, 0.0],
          [-0.2298906922, -0.2093165388, -0.9504403486],
          [0.7027741768, 0.6398791391, -0.3109069696]]
      t: [5.9245623508, 930.6433500592, 3671.2856566486]
  - name: cam6
    source:
      type: synthetic
      scene: charuco
      board: board-7x5.yaml
      seed: 3
      fps: 2
      width: 1280
      height: 720
      pixel_format: rgb24
    calibration:
      width: 1280
      height: 720
      K: [[935.1710801088, 0, 630.1017645594], [0, 936.1062511889, 359.5556649071], [0, 0, 1]]
      dist: [-0.1252210085, 0.0743745088, -0.0003024919, -0.0003096693, -0.0043577263]
      R: [[0.9986517878, 0.051909602, -0.0],
          [0.0172796135, -0.3324301527, -0.9429695692],
          [-0.048949175, 0.9416982461, -0.3328789442]]
      t: [146.0243288486, 903.3830608598, 3708.9041281856]
  - name: cam7
    source:
      type: synthetic
      scene: charuco
      board: board-7x5.yaml
      seed: 3
      fps: 2
      width: 1280
      height: 720
      pixel_format: rgb24
    calibration:
      width: 1280
      height: 720
      K: [[889.4230004699, 0, 638.0262068279], [0, 890.3124234704, 367.8082074043], [0, 0, 1]]
      dist: [-0.2475713028, 0.0565038761, 0.0002115815, 0.0007171997, -0.0074117498]
      R: [[0.6184092239, 0.7858562412, -0.0],
          [0.280293727, -0.2205698919, -0.9342292809],
          [-0.7341699112, 0.5777360045, -0.3566730304]]
      t: [76.1007896444, 957.0494879507, 3789.7000126392]
