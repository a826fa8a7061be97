# One frame set's poses. Times are CLOCK_MONOTONIC nanoseconds of the publishing host.
string rig
uint64 seq
int64 stamp_ns
int64 publish_ns
uint32 skeleton_id
Person[] persons
