# One 3D joint in metres, in the rig calibration's world frame.
float32 x
float32 y
float32 z
float32 confidence
