"""torch.load of a checkpoint mvpctl train wrote: official names in order, shapes, shared aliases.

usage: check_torch_load.py MODEL.pth EXPECTED.txt   (EXPECTED: one 'name dim0xdim1..' per line)
exit 77 when this interpreter has no torch (the test then skips).
"""
import sys

try:
    import torch
except ImportError:
    sys.exit(77)

sd = torch.load(sys.argv[1], map_location="cpu")
expected = []
with open(sys.argv[2]) as f:
    for line in f:
        name, _, shape = line.strip().partition(" ")
        expected.append((name, [int(x) for x in shape.split("x")] if shape else []))
names = list(sd.keys())
if names != [n for n, _ in expected]:
    missing = sorted(set(n for n, _ in expected) - set(names))
    extra = sorted(set(names) - set(n for n, _ in expected))
    print("key mismatch; missing", missing[:5], "unexpected", extra[:5])
    sys.exit(1)
for name, shape in expected:
    if list(sd[name].shape) != shape:
        print("shape mismatch", name, list(sd[name].shape), shape)
        sys.exit(1)
for name in names:
    if name.startswith("decoder.pose_embed."):
        if not torch.equal(sd[name], sd[name[len("decoder."):]]):
            print("alias differs", name)
            sys.exit(1)
print("ok", len(names), "entries")
