uint16 joint_a
uint16 joint_b
