# One detected person. joints are indexed as the Skeleton with PoseFrame.skeleton_id says.
float32 score
uint32 id
Joint[] joints
