string name
float32 fps
uint64 frames
uint64 drops
