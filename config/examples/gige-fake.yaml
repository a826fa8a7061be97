# One GigE Vision camera: Aravis's fake camera serving GVCP/GVSP on 127.0.0.1. Inside a private
# network namespace (see docs/capture.md):
#   unshare -n bash -c 'ip link set lo up; ip link set lo multicast on;
#     mvpctl fake-gige --address 127.0.0.1 & sleep 1;
#     mvpctl record --config config/examples/gige-fake.yaml --out /tmp/gige1 --frames 30;
#     kill %1'
rig:
  name: gige-fake
  units: mm

cameras:
  - name: fake0
    source:
      type: gige
      address: 127.0.0.1      # opened by address: no discovery broadcast
      pixel_format: mono8
      width: 512
      height: 512
      fps: 25
      exposure_us: 10000
      gain_db: 1
      trigger: free-run
      packet_size: 1400
      packet_resend: true
      buffers: 8
    calibration:
      width: 512
      height: 512
      K: [[500, 0, 256], [0, 500, 256], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[1.0000000000, 0, 0],
          [0, -0.1240347346, -0.9922778767],
          [0, 0.9922778767, -0.1240347346]]
      t: [0, 992.2778767137, 4155.1636087385]

sync:
  tolerance_ms: 5
  max_wait_ms: 200
  ring_size: 8
  ring_policy: lossless
