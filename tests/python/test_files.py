# mvpd.read_recording / mvpd.Recording against recordings made by `mvpctl record`, and
# mvpd.read_frames against frames files; the located errors must be the C++ readers' sentences.
import io
import json
import os
import shutil
import subprocess
import zlib

import numpy as np
import pytest
from PIL import Image

import mvpd
from conftest import MVPCTL, SHARED_DIR

SOURCE_DIR = os.environ.get("MVPD_SOURCE_DIR", "")
TINY_RIG = os.path.join(SOURCE_DIR, "tests/training/data/tiny-rig.yaml")  # 2 cameras, 1 person


def mvpctl(*args, timeout=120):
    return subprocess.run([MVPCTL] + list(args), capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("rec") / "take")
    r = mvpctl("record", "--config", TINY_RIG, "--out", out, "--frames", "4")
    assert r.returncode == 0, r.stderr
    return out


def index_lines(directory):
    with open(os.path.join(directory, "index.jsonl")) as f:
        return [json.loads(line) for line in f if line.strip()]


def copy_of(recording, tmp_path):
    target = str(tmp_path / "copy")
    shutil.copytree(recording, target)
    return target


def cli_error(*args):
    """The sentence mvpctl prints for a bad input (its stderr without the 'mvpctl: ' prefix)."""
    r = mvpctl(*args)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    return r.stderr


# Catches decoded pixels, timestamps, camera order or ground truth that differ from what the
# recorder wrote: every frame is checked against its PNG decoded independently (PIL) from the
# bytes the index points at, and every stamp and gt entry against the index.
def test_recording_reads_back_exactly(recording):
    lines = index_lines(recording)
    with open(os.path.join(recording, "recording.json")) as f:
        manifest = json.load(f)
    rec = mvpd.Recording(recording)
    assert len(rec) == 4 == len(lines)
    assert rec.rig == manifest["rig"] and rec.has_checksums and rec.truncation_note == ""
    assert [c["name"] for c in rec.cameras] == ["cam0", "cam1"]
    sets = list(mvpd.read_recording(recording))
    assert len(sets) == 4
    for s, line in zip(sets, lines):
        assert s.index == line["set"] and s.source_index == line["src"]
        assert s.stamp_ns == line["ts"] and s.skew_ns == line["skew"]
        assert [f.camera for f in s.frames] == ["cam0", "cam1"] and len(s) == 2
        for cam, frame, entry in zip(manifest["cameras"], s.frames, line["frames"]):
            seq, device_ts, host_ts, offset, size = entry[:5]
            assert (frame.seq, frame.device_ts_ns, frame.host_ts_ns) == (seq, device_ts, host_ts)
            assert frame.image.dtype == np.uint8
            assert frame.image.shape == (cam["height"], cam["width"], 3)
            with open(os.path.join(recording, cam["file"]), "rb") as data:
                data.seek(offset)
                png = Image.open(io.BytesIO(data.read(size)))
                rgb = np.asarray(png.convert("RGB"))
            np.testing.assert_array_equal(frame.image[:, :, ::-1], rgb)  # BGR in memory
        assert s["cam1"] is not None and s["cam1"].camera == "cam1"
        gt = line["gt"]
        assert s.ground_truth_ids.tolist() == [p["id"] for p in gt]
        np.testing.assert_array_equal(s.ground_truth_mm,
                                      np.array([p["joints"] for p in gt], dtype=np.float64))
        assert s.ground_truth_mm.shape == (1, 15, 3)
    assert rec[-1].index == 3
    with pytest.raises(IndexError):
        rec[4]
    with pytest.raises(KeyError):
        sets[0]["no-such-camera"]


# Catches grey cameras read as 3-channel images (or garbled): a recording of one gray8 camera,
# written here as docs/recording.md lays it out, reads back as H x W arrays equal to the PNGs.
def test_gray_recording_reads_as_2d_images(tmp_path):
    rec_dir = tmp_path / "gray"
    rec_dir.mkdir()
    rng = np.random.default_rng(7)
    images = [rng.integers(0, 256, size=(6, 10), dtype=np.uint8) for _ in range(3)]
    lines, offset = [], 0
    with open(rec_dir / "g.png.bin", "wb") as data:
        for k, image in enumerate(images):
            buf = io.BytesIO()
            Image.fromarray(image, mode="L").save(buf, format="PNG")
            png = buf.getvalue()
            data.write(png)
            lines.append(json.dumps({"set": k, "src": k, "ts": 1000 + k, "skew": 0,
                                     "frames": [[k, 10 + k, 1000 + k, offset, len(png),
                                                 zlib.crc32(png)]]}))
            offset += len(png)
    (rec_dir / "index.jsonl").write_text("\n".join(lines) + "\n")
    (rec_dir / "recording.json").write_text(json.dumps({
        "format": "mvpd-recording", "version": 1, "rig": "gray", "codec": "png",
        "cameras": [{"name": "g", "width": 10, "height": 6, "pixel_format": "gray8",
                     "codec": "png", "file": "g.png.bin", "fps": 30}]}))
    sets = list(mvpd.read_recording(str(rec_dir)))
    assert [s.frames[0].host_ts_ns for s in sets] == [1000, 1001, 1002]
    for s, image in zip(sets, images):
        assert s.frames[0].image.shape == (6, 10)
        np.testing.assert_array_equal(s.frames[0].image, image)


# Catches a killed recorder's partial last line being refused (it is not corruption: the sets
# before it must still be read, and the truncation reported).
def test_partial_last_index_line_keeps_the_sets_before(recording, tmp_path):
    rec_dir = copy_of(recording, tmp_path)
    with open(os.path.join(rec_dir, "index.jsonl"), "a") as f:
        f.write('{"set":4,"src":4,"ts":')
    rec = mvpd.Recording(rec_dir)
    assert len(rec) == 4 and rec.truncation_note != ""


# Catches a missing directory crashing or raising without the C++ sentence.
def test_missing_directory(tmp_path):
    missing = str(tmp_path / "nothing-here")
    with pytest.raises(mvpd.NotFoundError) as e:
        mvpd.read_recording(missing)
    assert str(e.value) == missing + ": no such recording directory"
    assert isinstance(e.value, FileNotFoundError) and isinstance(e.value, mvpd.Error)
    assert str(e.value) in cli_error("replay-info", missing)


# Catches corrupted frame bytes being decoded silently (or crashing): the read of that set
# raises the checksum sentence `mvpctl replay-info --verify` prints; the sets before read fine.
def test_corrupted_frame_raises_the_located_sentence(recording, tmp_path):
    rec_dir = copy_of(recording, tmp_path)
    line = index_lines(rec_dir)[2]
    offset, size = line["frames"][1][3:5]
    with open(os.path.join(rec_dir, "cam1.png.bin"), "r+b") as f:
        f.seek(offset + size // 2)
        byte = f.read(1)
        f.seek(offset + size // 2)
        f.write(bytes([byte[0] ^ 0xFF]))
    rec = mvpd.Recording(rec_dir)
    sets = mvpd.read_recording(rec_dir)
    assert next(sets).index == 0 and next(sets).index == 1
    with pytest.raises(mvpd.InvalidInputError) as e:
        next(sets)
    message = str(e.value)
    assert "cam1.png.bin: frame 2 (set 2, camera 'cam1'): checksum mismatch" in message
    assert message in cli_error("replay-info", rec_dir, "--verify")
    with pytest.raises(mvpd.InvalidInputError):
        rec[2]


# Catches a malformed index line that is not the last being taken for truncation (silently
# losing the sets after it) or reported without its file and line.
def test_malformed_index_line_is_refused_with_its_place(recording, tmp_path):
    rec_dir = copy_of(recording, tmp_path)
    path = os.path.join(rec_dir, "index.jsonl")
    with open(path) as f:
        lines = f.read().splitlines()
    lines[1] = lines[1][: len(lines[1]) // 2]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    with pytest.raises(mvpd.InvalidInputError) as e:
        mvpd.Recording(rec_dir)
    assert "index.jsonl:2:" in str(e.value)
    assert str(e.value) in cli_error("replay-info", rec_dir)


# Catches a bad manifest crashing the reader: a manifest that is not JSON.
def test_bad_manifest(recording, tmp_path):
    rec_dir = copy_of(recording, tmp_path)
    with open(os.path.join(rec_dir, "recording.json"), "w") as f:
        f.write("{not json")
    with pytest.raises(mvpd.InvalidInputError) as e:
        mvpd.read_recording(rec_dir)
    assert "recording.json: not valid JSON" in str(e.value)


# Catches the frames reader losing or changing values: the fixtures' frames.json (the MvP
# authors' evaluation input) must read back as its JSON says, predictions rounded to float32
# as `mvpctl eval` reads them.
def test_read_frames_matches_the_file():
    path = os.path.join(SHARED_DIR, "fixtures/eval/panoptic-small/frames.json")
    with open(path) as f:
        raw = json.load(f)
    frames = mvpd.read_frames(path)
    assert frames.format == "panoptic" and frames.num_joints == 15
    assert len(frames.frames) == len(raw)
    for got, want in zip(frames.frames, raw):
        assert got.frame == want["frame"] and got.stamp_ns is None
        gt = np.array([p["joints_mm"] for p in want["gt"]], dtype=np.float64)
        np.testing.assert_array_equal(got.gt.joints_mm, gt.reshape(len(want["gt"]), 15, 3))
        vis = np.array([[v > 0 for v in p["vis"]] for p in want["gt"]], dtype=bool)
        np.testing.assert_array_equal(got.gt.visible, vis.reshape(len(want["gt"]), 15))
        pred = np.array([p["joints_mm"] for p in want["pred"]], dtype=np.float32)
        np.testing.assert_array_equal(got.pred.joints_mm,
                                      pred.astype(np.float64).reshape(len(want["pred"]), 15, 3))
        np.testing.assert_array_equal(
            got.pred.scores, np.array([p["score"] for p in want["pred"]], np.float32))
        assert got.pred.ids.tolist() == [0] * len(want["pred"])


# Catches a tracked file of `mvpctl track` (the tracker's writer) not reading back: ids, stamps
# and joint scores must come through.
def test_read_frames_reads_mvpctl_track_output(tmp_path):
    rows = []
    for k in range(6):
        joints = [[1000.0 + 10 * k + j, 2000.0, 900.0 + 50 * j] for j in range(15)]
        rows.append({"frame": k, "stamp_ns": 1_000_000_000 + k * 33_333_333, "gt": [],
                     "pred": [{"joints_mm": joints, "score": 0.9, "valid": 0,
                               "joint_scores": [0.8] * 15}]})
    raw = tmp_path / "raw.json"
    raw.write_text(json.dumps({"format": "panoptic", "frames": rows}))
    rig = tmp_path / "track.yaml"
    rig.write_text(TRACK_RIG)
    out = tmp_path / "tracked.json"
    r = mvpctl("track", str(raw), "--config", str(rig), "-o", str(out))
    assert r.returncode == 0, r.stderr
    frames = mvpd.read_frames(str(out))
    assert [f.stamp_ns for f in frames.frames] == [row["stamp_ns"] for row in rows]
    ids = [int(i) for f in frames.frames for i in f.pred.ids if i > 0]
    assert ids and set(ids) == {ids[0]}  # one person, one track id


# Catches frames-file errors raised without the sentence `mvpctl eval` prints, or a crash.
def test_read_frames_bad_files(tmp_path):
    missing = str(tmp_path / "none.json")
    with pytest.raises(mvpd.NotFoundError) as e:
        mvpd.read_frames(missing)
    assert str(e.value) in cli_error("eval", missing)
    bad = tmp_path / "bad.json"
    j15 = [[0.0, 0.0, 0.0]] * 15
    bad.write_text(json.dumps([{"frame": 0, "gt": [{"joints_mm": j15}],
                                "pred": [{"joints_mm": j15, "score": 1, "valid": 0},
                                         {"joints_mm": j15[:14], "score": 1, "valid": 0}]}]))
    with pytest.raises(mvpd.InvalidInputError) as e:
        mvpd.read_frames(str(bad))
    assert "frames[0].pred[1].joints_mm" in str(e.value)
    assert str(e.value) in cli_error("eval", str(bad))
    with pytest.raises(mvpd.InvalidInputError):
        mvpd.read_frames(str(bad), format="no-such-format")
    with pytest.raises(TypeError):
        mvpd.read_frames(42)


TRACK_RIG = """\
rig:
  name: track-test
cameras:
  - name: a
    source: {type: synthetic, fps: 30, width: 64, height: 48}
    calibration:
      width: 64
      height: 48
      K: [[50, 0, 32], [0, 50, 24], [0, 0, 1]]
      dist: [0, 0, 0, 0, 0]
      R: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
      t: [0, 0, 3000]
tracking:
  enabled: true
"""
