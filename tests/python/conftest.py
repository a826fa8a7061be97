# Shared fixtures of the Python module's tests (run by ctest inside scripts/test.sh's private
# network namespace; tests/python/CMakeLists.txt sets PYTHONPATH, MVPCTL and MVPD_SHARED_DIR).
import itertools
import os
import signal
import subprocess
import sys
import time

import pytest

MVPCTL = os.environ.get("MVPCTL", "")
SHARED_DIR = os.environ.get("MVPD_SHARED_DIR", "")
_counter = itertools.count()


def pytest_configure(config):
    if not MVPCTL or not os.access(MVPCTL, os.X_OK):
        raise pytest.UsageError("MVPCTL must name the mvpctl binary (ctest sets it)")


class Topics:
    """Topics of their own for one test: tests of the whole suite share one namespace and domain."""

    def __init__(self, name):
        tag = "py%d_%d_%s" % (os.getpid(), next(_counter), name)
        self.poses = "mvpd/%s/poses" % tag
        self.skeleton = "mvpd/%s/skeleton" % tag
        self.status = "mvpd/%s/status" % tag

    def flags(self):
        return ["--loopback", "--topic", self.poses, "--skeleton-topic", self.skeleton,
                "--status-topic", self.status]

    def kwargs(self):
        return dict(topic=self.poses, loopback=True, skeleton_topic=self.skeleton,
                    status_topic=self.status)


@pytest.fixture
def topics(request):
    return Topics(request.node.name.replace("[", "_").replace("]", "")[:40])


class Publisher:
    """`mvpctl pub --synthetic` as a child process, stopped (SIGINT) at the end of the test."""

    def __init__(self, topics, *args):
        self.proc = subprocess.Popen([MVPCTL, "pub", "--synthetic", "--quiet"] + topics.flags()
                                     + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def wait(self, timeout):
        out, err = self.proc.communicate(timeout=timeout)
        return self.proc.returncode, out.decode(), err.decode()

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for stream in (self.proc.stdout, self.proc.stderr):
            stream.close()


@pytest.fixture
def publish(topics):
    started = []

    def start(*args):
        p = Publisher(topics, *args)
        started.append(p)
        return p

    yield start
    for p in started:
        p.stop()


def run_python(code, timeout=60, env_extra=None, **kwargs):
    """Runs `code` in a fresh interpreter (this one, same PYTHONPATH); returns the CompletedProcess."""
    env = dict(os.environ)
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=timeout, env=env, **kwargs)


def wait_until(predicate, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()
