# ChArUco calibration board (mvpctl calib board); print at true scale.
# mvpctl calib board --squares 7x5 --square-mm 100 --marker-mm 75 --dictionary DICT_4X4_50 -o board-7x5.yaml
type: charuco
squares_x: 7  # columns
squares_y: 5  # rows
square_mm: 100
marker_mm: 75
dictionary: DICT_4X4_50
