#!/usr/bin/python3
"""Times the MvP authors' own code (sail-sg/mvp) on the r18-3view fixture, for the side-by-side
comparison with `mvpctl bench` in docs/performance.md. Their code stays in a folder outside this
repository (a fetch of sail-sg/mvp, unedited); this script only puts stand-ins in front of it:

    scripts/authors-bench.py --mvp-src /work/scratch/mvp-authors \\
        --fixture ../shared/fixtures/mvp/r18-3view --threads 2 --iterations 10 \\
        [--wait-policy shipped|passive]

Runs with Debian's /usr/bin/python3: python3-torch (1.13, CPU), python3-opencv, python3-scipy,
python3-easydict, python3-yaml, python3-numpy. Nothing from PyPI.

Stand-ins, written to a temporary folder that precedes their code on sys.path:
- `mmcv` with only `runner.get_dist_info()` -> (0, 1);
- `torchvision` 0.8.2 with exact `ToTensor`, `Normalize`, `Compose` (their util/misc.py reads
  the version; their validate_3d.py builds the input transform from these three);
- `Deformable` (their compiled CUDA extension): `deform_forward` calls their own pure-PyTorch
  reference `deform_core_pytorch` (F.grid_sample, bilinear, zeros, align_corners=False,
  grid = 2 * loc - 1), which is the kernel's sampling rule;
- `SetCriterion.to` and `torch.Tensor.cuda` are no-ops (the constructor moves the loss to CUDA).
Their dataset loader is not used: the fixture's decoded images go through their preprocessing
steps and the fixture's `inputs.pt` gives the per-view meta (cameras, affine, centre, scale) in
the dtypes their DataLoader produces.

Each of 1 warm-up and N timed iterations runs, timed with time.perf_counter:
- preprocess: per view what JointsDataset.__getitem__ does after cv2.imread (cvtColor BGR->RGB,
  get_scale, get_affine_transform, cv2.warpAffine INTER_LINEAR, ToTensor, Normalize) and the
  DataLoader's collate (stack to a batch of 1);
- backbone: their `self.backbone(...)` call (forward hooks on model.backbone);
- decoder: the rest of `model(views=..., meta=...)` under torch.no_grad (the torch.cat of the
  views, camera rays, query adaptation, the decoder, the class and pose heads);
- postprocess: what validate_3d does with the output (mm poses, scores, threshold, to numpy).
Not timed: PNG decoding, building the meta dicts (their loader makes them per sample; mvpd
builds its rig once), the DataLoader's worker machinery.
Against `mvpctl bench` with the fixture's model_config.yaml, 3 views 640x360, 10 instances: the
same stages and network shapes, but mvpctl bench feeds random frames and weights on a
synthetic ring rig, and mvpd computes the camera rays once per rig (in its warm-up) where their
forward recomputes them on every call (counted here in the decoder).

The poses, scores and valid flags of the warm-up and of the last timed run are checked against
the fixture's expected.pt (final poses within 0.05 mm, same valid flags); a mismatch exits 1.
Prints median (the sorted list's element n/2, as `mvpctl bench`), min and max ms per stage.
"""
import argparse
import os
import sys
import tempfile
import textwrap

STANDINS = {
    "mmcv/__init__.py": """
        from . import runner
        """,
    "mmcv/runner/__init__.py": """
        def get_dist_info():
            return 0, 1
        """,
    "torchvision/__init__.py": """
        __version__ = '0.8.2'
        from . import transforms
        """,
    # torchvision 0.8.2's code paths for a uint8 HWC numpy image and a float tensor.
    "torchvision/transforms/__init__.py": """
        import torch

        class Compose:
            def __init__(self, transforms):
                self.transforms = transforms

            def __call__(self, img):
                for t in self.transforms:
                    img = t(img)
                return img

        class ToTensor:
            def __call__(self, pic):
                if pic.ndim == 2:
                    pic = pic[:, :, None]
                img = torch.from_numpy(pic.transpose((2, 0, 1))).contiguous()
                if isinstance(img, torch.ByteTensor):
                    return img.float().div(255)
                return img

        class Normalize:
            def __init__(self, mean, std, inplace=False):
                self.mean, self.std, self.inplace = mean, std, inplace

            def __call__(self, tensor):
                if not self.inplace:
                    tensor = tensor.clone()
                dtype = tensor.dtype
                mean = torch.as_tensor(self.mean, dtype=dtype, device=tensor.device)
                std = torch.as_tensor(self.std, dtype=dtype, device=tensor.device)
                if mean.ndim == 1:
                    mean = mean.view(-1, 1, 1)
                if std.ndim == 1:
                    std = std.view(-1, 1, 1)
                tensor.sub_(mean).div_(std)
                return tensor
        """,
    "Deformable.py": """
        def deform_forward(value, spatial_shapes, level_start_index, sampling_locations,
                           attention_weights, im2col_step):
            # Their own CPU reference for the CUDA kernel (imported late: deform_func imports us).
            from models.ops.functions.deform_func import deform_core_pytorch
            shapes = [(int(h), int(w)) for h, w in spatial_shapes.tolist()]
            return deform_core_pytorch(value, shapes, sampling_locations, attention_weights)

        def deform_backward(*args):
            raise RuntimeError('the benchmark stand-in for the CUDA op has no backward pass')
        """,
}

FIXTURE_FILES = ["model_config.yaml", "model.pth.tar", "inputs.pt", "expected.pt"]


def fail(message, code=2):
    print("authors-bench: " + message, file=sys.stderr)
    sys.exit(code)


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--mvp-src", required=True, help="a checkout of sail-sg/mvp (unedited)")
    p.add_argument("--fixture", required=True, help="the r18-3view fixture folder")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--wait-policy", choices=["shipped", "passive"], default="shipped",
                   help="shipped: leave the environment as it is; passive: OMP_WAIT_POLICY=PASSIVE")
    a = p.parse_args()
    if a.threads < 1 or a.iterations < 1:
        fail("--threads and --iterations must be at least 1")
    a.mvp_src = os.path.abspath(a.mvp_src)
    a.fixture = os.path.abspath(a.fixture)
    model_file = os.path.join(a.mvp_src, "lib", "models", "multi_view_pose_transformer.py")
    if not os.path.isfile(model_file):
        fail(f"{a.mvp_src} is not a sail-sg/mvp checkout: {model_file} is missing")
    for name in FIXTURE_FILES + [f"images/view_{v}.png" for v in range(3)]:
        if not os.path.isfile(os.path.join(a.fixture, name)):
            fail(f"the fixture {a.fixture} has no {name}")
    return a


def ensure_wait_policy(args):
    # libgomp reads OMP_WAIT_POLICY once, when torch loads it: re-exec before importing torch.
    if args.wait_policy == "passive" and os.environ.get("OMP_WAIT_POLICY") != "PASSIVE":
        env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
        os.execve(sys.executable, [sys.executable] + sys.argv, env)


def write_standins(folder):
    for rel, text in STANDINS.items():
        path = os.path.join(folder, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(textwrap.dedent(text).lstrip())


def stats(values):
    s = sorted(values)
    return s[len(s) // 2], s[0], s[-1]


def main():
    args = parse_args()
    ensure_wait_policy(args)

    import time

    import cv2
    import numpy as np
    import torch

    torch.set_num_threads(args.threads)

    with tempfile.TemporaryDirectory(prefix="authors-bench-") as standins:
        write_standins(standins)
        # Their run/ scripts put lib/ first; their decoder also imports `lib.models...`.
        sys.path[:0] = [standins, os.path.join(args.mvp_src, "lib"), args.mvp_src]
        import torchvision.transforms as transforms
        from core.config import config, update_config
        import models.multi_view_pose_transformer as mvp
        from utils.transforms import get_affine_transform, get_scale

        torch.Tensor.cuda = lambda self, *a, **k: self
        mvp.SetCriterion.to = lambda self, *a, **k: self

        update_config(os.path.join(args.fixture, "model_config.yaml"))
        torch.manual_seed(1)
        model = mvp.get_mvp(config, is_train=True)  # as their validate_3d.py builds it
        state = torch.load(os.path.join(args.fixture, "model.pth.tar"), map_location="cpu")
        model.load_state_dict(state)
        model.eval()

    inputs = torch.load(os.path.join(args.fixture, "inputs.pt"))
    expected = torch.load(os.path.join(args.fixture, "expected.pt"))
    V = inputs["views"].shape[0]
    meta = []
    for v in range(V):
        m = {k: t[v:v + 1] for k, t in inputs.items() if k != "views" and "." not in k}
        m["camera"] = {k[len("camera."):]: t[v:v + 1]
                       for k, t in inputs.items() if k.startswith("camera.")}
        meta.append(m)

    # Decoded outside the timed region, as mvpctl bench hands decoded frames to the pipeline.
    images = []
    for v in range(V):
        path = os.path.join(args.fixture, "images", f"view_{v}.png")
        img = cv2.imread(path, cv2.IMREAD_COLOR | cv2.IMREAD_IGNORE_ORIENTATION)
        if img is None:
            fail(f"cannot decode {path}")
        images.append(img)
    image_size = np.array(config.NETWORK.IMAGE_SIZE)
    transform = transforms.Compose([
        transforms.ToTensor(),
        transforms.Normalize(mean=[0.485, 0.456, 0.406], std=[0.229, 0.224, 0.225]),
    ])

    def preprocess():
        # JointsDataset.__getitem__ after imread, then default_collate's stack (batch of 1).
        views = []
        for img in images:
            if config.DATASET.COLOR_RGB:
                img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
            height, width, _ = img.shape
            c = np.array([width / 2.0, height / 2.0])
            s = get_scale((width, height), image_size)
            trans = get_affine_transform(c, s, 0, image_size, inv=0)
            crop = cv2.warpAffine(img, trans, (int(image_size[0]), int(image_size[1])),
                                  flags=cv2.INTER_LINEAR)
            views.append(torch.stack([transform(crop)], 0))
        return views

    marks = {}
    model.backbone.register_forward_pre_hook(
        lambda mod, inp: marks.__setitem__("b0", time.perf_counter()))
    model.backbone.register_forward_hook(
        lambda mod, inp, out: marks.__setitem__("b1", time.perf_counter()))

    threshold = config.DECODER.inference_conf_thr[0]

    def run_once():
        t0 = time.perf_counter()
        views = preprocess()
        t1 = time.perf_counter()
        with torch.no_grad():
            output = model(views=views, meta=meta)
        t2 = time.perf_counter()
        # validate_3d's post-processing.
        bs, nq = output["pred_logits"].shape[:2]
        poses = output["pred_poses"]["outputs_coord"].view(bs, nq, -1, 3)
        poses = model.norm2absolute(poses)
        nj = poses.shape[2]
        score = output["pred_logits"][:, :, 1:2].sigmoid().unsqueeze(2).expand(-1, -1, nj, -1)
        valid = (score > threshold).float() - 1
        pred = torch.cat([poses, valid, score], dim=-1).detach().cpu().numpy()
        t3 = time.perf_counter()
        backbone = marks["b1"] - marks["b0"]
        ms = {"preprocess": (t1 - t0) * 1e3, "backbone": backbone * 1e3,
              "decoder": (t2 - t1 - backbone) * 1e3, "postprocess": (t3 - t2) * 1e3,
              "total": (t3 - t0) * 1e3}
        return views, pred[0], ms

    def check(views, pred, label):
        views_diff = (torch.cat(views, 0) - inputs["views"]).abs().max().item()
        pose_diff = float(np.abs(pred[..., 0:3] - expected["final_poses_mm"].numpy()).max())
        score_diff = float(np.abs(pred[:, 0, 4] - expected["final_scores"].numpy()).max())
        same_valid = bool((pred[:, 0, 3] == expected["final_valid"].numpy()).all())
        print(f"check ({label}): network input max |diff| {views_diff:.3g}, final poses max |diff| "
              f"{pose_diff:.4f} mm, scores {score_diff:.3g}, valid flags "
              f"{'equal' if same_valid else 'DIFFER'}")
        if pose_diff > 0.05 or not same_valid:
            fail(f"the authors' output does not match {args.fixture}/expected.pt", 1)

    print(f"authors' code: {args.mvp_src}; fixture: {args.fixture}; torch {torch.__version__}, "
          f"threads {torch.get_num_threads()}, OMP_WAIT_POLICY="
          f"{os.environ.get('OMP_WAIT_POLICY', '(unset)')}, fp32, {V} views "
          f"{images[0].shape[1]}x{images[0].shape[0]}")
    views, pred, _ = run_once()  # warm-up
    check(views, pred, "warm-up")
    runs = []
    for _ in range(args.iterations):
        views, pred, ms = run_once()
        runs.append(ms)
    check(views, pred, "last timed run")
    print(f"{args.iterations} timed runs, ms per frame set: median / min / max")
    for stage in ["preprocess", "backbone", "decoder", "postprocess", "total"]:
        med, lo, hi = stats([r[stage] for r in runs])
        print(f"  {stage:<12} {med:9.1f} {lo:9.1f} {hi:9.1f}")


if __name__ == "__main__":
    main()
