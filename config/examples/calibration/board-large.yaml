# A large ChArUco board (1.2 x 0.96 m, e.g. printed on foam board) for rigs whose cameras stand
# 4-5 m from the volume, like synthetic-5cam-board.yaml.
# mvpctl calib board --squares 5x4 --square-mm 240 --marker-mm 180 --dictionary DICT_4X4_50 -o board-large.yaml
type: charuco
squares_x: 5  # columns
squares_y: 4  # rows
square_mm: 240
marker_mm: 180
dictionary: DICT_4X4_50
