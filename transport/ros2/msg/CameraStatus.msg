string name
float32 fps
uint64 frames
uint64 drops
string state
float32 clock_offset_ms
string source_host
int64 source_pid
