# One person of a frame set. joints are indexed as the Skeleton with PoseFrame.skeleton_id says.
# state: STATE_UNTRACKED when no tracker ran (id 0); STATE_COASTING marks a track not seen in this
# frame set, whose pose is predicted. Subscribers refuse a frame with another state value.
uint8 STATE_UNTRACKED=0
uint8 STATE_TENTATIVE=1
uint8 STATE_CONFIRMED=2
uint8 STATE_COASTING=3

float32 score   # 0..1, of the track's last matched detection
uint32 id       # track id >= 1, never reused within a run; 0 = untracked
uint8 state     # one of the STATE_* constants above
float32 age_s   # seconds since the track began (0 when untracked)
Joint[] joints
