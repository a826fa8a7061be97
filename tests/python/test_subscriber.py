# mvpd.Subscriber against a real `mvpctl pub --synthetic` over Cyclone DDS (loopback, in the
# test namespace), and its bad use. Each test names the failure it catches.
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import mvpd
from conftest import run_python

RIG = "pytest-rig"


def collect(sub, count, timeout=30):
    frames = []
    end = time.monotonic() + timeout
    while len(frames) < count and time.monotonic() < end:
        frame = sub.next(timeout_s=1.0)
        if frame is not None:
            frames.append(frame)
    return frames


# Catches frames garbled on the way to numpy (layout, strides, dtype, a joint copied to the
# wrong person), wrong ids/states/ages, and a missing skeleton or status: every received frame
# must equal the synthetic frame of its seq, bit for bit.
def test_receives_the_synthetic_stream(topics, publish):
    with mvpd.Subscriber(**topics.kwargs()) as sub:
        publish("--persons", "4", "--rate", "100", "--rig", RIG)
        frames = collect(sub, 30)
        assert len(frames) == 30
        seqs = [f.seq for f in frames]
        assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
        for f in frames:
            assert f.rig == RIG
            assert f.joints.dtype == np.float32 and f.joints.shape == (4, 15, 4)
            assert f.joints.flags.c_contiguous
            expected = mvpd.synthetic_frame(f.seq, 4, rig=RIG, stamp_ns=f.stamp_ns)
            np.testing.assert_array_equal(f.joints, expected.joints)
            np.testing.assert_array_equal(f.ids, np.array([1, 2, 3, 4], dtype=np.uint32))
            assert f.states.tolist() == [int(mvpd.TrackState.CONFIRMED)] * 4
            np.testing.assert_array_equal(f.age_s, expected.age_s)
            assert f.age_s[0] == np.float32((f.seq % 3000) / 30)
            assert 0 < f.stamp_ns <= f.publish_ns <= f.receive_ns <= time.monotonic_ns()
            assert len(f) == 4
        persons = frames[-1].persons
        assert [p.id for p in persons] == [1, 2, 3, 4]
        assert persons[2].state == mvpd.TrackState.CONFIRMED
        # A person's joints are a view into the frame's array, not a copy.
        assert np.shares_memory(persons[2].joints, frames[-1].joints)
        np.testing.assert_array_equal(persons[2].joints, frames[-1].joints[2])

        skeleton = sub.skeleton(timeout_s=10)
        assert skeleton is not None and skeleton.skeleton_id == frames[-1].skeleton_id
        assert skeleton.joint_names[:3] == ["neck", "nose", "mid_hip"]
        assert len(skeleton.joint_names) == 15
        assert all(0 <= a < 15 and 0 <= b < 15 for a, b in skeleton.bones) and skeleton.bones
        assert frames[-1].skeleton is skeleton or sub.next(5).skeleton is skeleton

        status = sub.status(timeout_s=10)  # mvpctl pub sends one a second
        assert status is not None and status["rig"] == RIG
        assert status["frames_published"] > 0 and isinstance(status["cameras"], list)
        assert sub.received >= 30 and sub.rejected == 0


# Catches a packing bug that synthetic_frame() (the same packing code) would share: the arrays
# must equal, value for value, what `mvpctl echo --json` (the C++ reader, printing shortest
# round-trip floats) prints for the same frames.
def test_frames_equal_mvpctl_echo(topics, publish):
    import json
    from conftest import MVPCTL

    with mvpd.Subscriber(**topics.kwargs()) as sub:
        echo = subprocess.Popen([MVPCTL, "echo", "--json", "--count", "20", "--timeout", "60",
                                 "--loopback", "--topic", topics.poses],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            time.sleep(1.0)  # echo's reader discovered before the first frame
            publish("--persons", "5", "--rate", "50")
            frames = {f.seq: f for f in collect(sub, 40)}
            out, err = echo.communicate(timeout=60)
        finally:
            if echo.poll() is None:
                echo.kill()
                echo.wait()
    assert echo.returncode == 0, err
    compared = 0
    for line in out.splitlines():
        want = json.loads(line)
        got = frames.get(want["seq"])
        if got is None:
            continue
        compared += 1
        assert (got.stamp_ns, got.publish_ns) == (want["stamp_ns"], want["publish_ns"])
        joints = np.array([[[j["x"], j["y"], j["z"], j["confidence"]] for j in p["joints"]]
                           for p in want["persons"]], dtype=np.float32)
        np.testing.assert_array_equal(got.joints, joints)
        assert got.ids.tolist() == [p["id"] for p in want["persons"]]
        np.testing.assert_array_equal(got.age_s, np.array([p["age_s"] for p in want["persons"]],
                                                          dtype=np.float32))
        np.testing.assert_array_equal(got.scores, np.array([p["score"] for p in want["persons"]],
                                                           dtype=np.float32))
        assert [mvpd.TrackState(int(s)).name.lower() for s in got.states] == \
            [p["state"] for p in want["persons"]]
    assert compared >= 10


# Catches a callback form that never calls back, calls from several threads at once, or whose
# thread outlives close().
def test_callback_form(topics, publish):
    got = []
    threads = set()
    done = threading.Event()

    def on_frame(frame):
        threads.add(threading.current_thread().name)
        got.append(frame.seq)
        if len(got) >= 10:
            done.set()

    sub = mvpd.Subscriber(callback=on_frame, **topics.kwargs())
    publish("--persons", "2", "--rate", "100")
    assert done.wait(30), "no frames reached the callback"
    sub.close()
    assert threads == {"mvpd-subscriber"}
    assert not sub._thread.is_alive()
    count = len(got)
    time.sleep(0.2)
    assert len(got) == count  # nothing delivered after close()
    with pytest.raises(mvpd.InvalidInputError):
        sub.next(0)


# Catches an exception in the callback killing delivery (it is reported and counted instead).
def test_callback_exception_is_counted_and_delivery_goes_on(topics, publish, monkeypatch):
    got = []
    done = threading.Event()
    reported = []
    monkeypatch.setattr(sys, "unraisablehook", lambda u: reported.append(u.exc_value))

    def on_frame(frame):
        got.append(frame.seq)
        if len(got) >= 5:
            done.set()
        if len(got) <= 2:
            raise RuntimeError("boom")

    with mvpd.Subscriber(callback=on_frame, **topics.kwargs()) as sub:
        publish("--persons", "1", "--rate", "100")
        assert done.wait(30)
    assert sub.callback_errors == 2
    assert [str(e) for e in reported] == ["boom", "boom"]


# Catches next() ignoring its timeout (hang) or returning something other than None.
def test_next_times_out_with_none(topics):
    with mvpd.Subscriber(**topics.kwargs()) as sub:
        start = time.monotonic()
        assert sub.next(timeout_s=0.3) is None
        assert 0.25 <= time.monotonic() - start < 10
        assert sub.next(timeout_s=0) is None
        assert sub.skeleton() is None and sub.status() is None


# Catches the GIL held during a wait: another Python thread must keep running meanwhile.
def test_gil_is_released_while_waiting(topics):
    with mvpd.Subscriber(**topics.kwargs()) as sub:
        ticks = []
        stop = threading.Event()

        def count():
            while not stop.is_set():
                ticks.append(1)
                time.sleep(0.001)

        t = threading.Thread(target=count)
        t.start()
        sub.next(timeout_s=1.0)
        stop.set()
        t.join()
        assert len(ticks) > 20  # hundreds with the GIL free; a held GIL allows a handful


# Catches an unbounded queue or one that drops the newest frames: a consumer that does not read
# keeps the newest `queue` frames, and the rest are counted as dropped.
def test_queue_keeps_the_newest_frames(topics, publish):
    with mvpd.Subscriber(queue=5, reliability="reliable", history=1000, **topics.kwargs()) as sub:
        pub = publish("--persons", "1", "--rate", "0", "--count", "200", "--reliability",
                      "reliable", "--history", "1000", "--wait-subscribers", "1")
        rc, _, err = pub.wait(60)
        assert rc == 0, err
        deadline = time.monotonic() + 10
        while sub.received < 200 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert sub.received == 200
        assert sub.pending == 5 and sub.dropped == 195
        seqs = [sub.next(0).seq for _ in range(5)]
        assert seqs == list(range(195, 200))
        assert sub.next(0) is None


# Catches bad arguments crashing the interpreter or raising without the C++ side's sentence.
def test_bad_use_raises_python_exceptions(topics):
    with pytest.raises(TypeError):
        mvpd.Subscriber(domain="zero", loopback=True)
    with pytest.raises(mvpd.InvalidInputError) as e:
        mvpd.Subscriber(domain=300, loopback=True)
    assert str(e.value) == "transport.domain: 300 is out of range 0..232"
    assert isinstance(e.value, ValueError) and e.value.code == "invalid_input"
    with pytest.raises(mvpd.InvalidInputError) as e:
        mvpd.Subscriber(reliability="sometimes", loopback=True)
    assert "unknown reliability 'sometimes'" in str(e.value)
    with pytest.raises(mvpd.InvalidInputError) as e:
        mvpd.Subscriber(topic="", loopback=True)
    assert str(e.value) == "transport.pose_topic: '' is empty"
    with pytest.raises(mvpd.InvalidInputError):
        mvpd.Subscriber(cyclonedds_xml="<CycloneDDS><Domain", domain=7)
    with pytest.raises(mvpd.InvalidInputError):
        mvpd.Subscriber(queue=0, **topics.kwargs())
    with pytest.raises(TypeError):
        mvpd.Subscriber(callback=42, **topics.kwargs())
    with pytest.raises(TypeError):
        mvpd.Subscriber(**topics.kwargs(), no_such_option=1)
    sub = mvpd.Subscriber(**topics.kwargs())
    with pytest.raises(mvpd.InvalidInputError):
        sub.next(timeout_s=-1)
    with pytest.raises(mvpd.InvalidInputError):
        sub.skeleton(timeout_s=float("nan"))
    with pytest.raises(TypeError):
        sub.next(timeout_s="soon")
    sub.close()
    sub.close()  # idempotent
    with pytest.raises(mvpd.CancelledError) as e:
        sub.next(0)
    assert str(e.value) == "this mvpd.Subscriber is closed"
    assert list(sub) == []  # iteration of a closed subscriber simply ends
    with pytest.raises(mvpd.InvalidInputError):
        mvpd.synthetic_frame(0, -1)


# Catches iteration that does not end when another thread closes the subscriber.
def test_close_from_another_thread_ends_iteration(topics):
    sub = mvpd.Subscriber(**topics.kwargs())
    ended = threading.Event()

    def iterate():
        for _ in sub:
            pass
        ended.set()

    t = threading.Thread(target=iterate)
    t.start()
    time.sleep(0.2)
    sub.close()
    assert ended.wait(10)
    t.join()


# Catches a wait Ctrl-C cannot interrupt (the process would have to be killed).
def test_ctrl_c_interrupts_a_wait(topics):
    code = (
        "import mvpd, sys\n"
        "sub = mvpd.Subscriber(topic=%r, loopback=True)\n"
        "print('waiting', flush=True)\n"
        "try:\n"
        "    sub.next()\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n" % topics.poses
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "waiting"
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 3, err
    assert "interrupted" in out


# Catches a crash or hang at interpreter exit with subscribers still open: one iterated by a
# daemon thread, one delivering to a callback, one idle, all receiving frames when exit comes.
def test_interpreter_exits_cleanly_with_subscribers_open(topics, publish):
    publish("--persons", "3", "--rate", "200")
    code = (
        "import threading, mvpd\n"
        "kw = dict(topic=%r, loopback=True)\n"
        "a = mvpd.Subscriber(**kw)\n"
        "got = threading.Event()\n"
        "b = mvpd.Subscriber(callback=lambda f: got.set(), **kw)\n"
        "c = mvpd.Subscriber(**kw)\n"
        "def loop():\n"
        "    for f in a: pass\n"
        "threading.Thread(target=loop, daemon=True).start()\n"
        "assert got.wait(30)\n"
        "assert c.next(30) is not None\n"
        "print('exiting', flush=True)\n" % topics.poses
    )
    result = run_python(code, timeout=60)
    assert result.returncode == 0, result.stderr
    assert "exiting" in result.stdout
    assert "Fatal" not in result.stderr and "terminate" not in result.stderr
