# Published once a second.
string rig
int64 stamp_ns
string state
CameraStatus[] cameras
uint64 sync_drops
float32 inference_fps
float32 inference_p50_ms
float32 inference_p99_ms
uint64 frames_published
uint64 publish_drops
