# Joint names and bones; published TRANSIENT_LOCAL (subscribe with durability transient_local).
string rig
uint32 skeleton_id
string name
string[] joint_names
Bone[] bones
