"""mvpd for Python: the live pose stream and recorded data, as numpy arrays.

    import mvpd
    with mvpd.Subscriber(domain=0, topic="mvpd/poses") as sub:
        for frame in sub:                      # Ctrl-C interrupts the wait
            print(frame.seq, frame.ids, frame.joints.shape)   # joints: N x J x 4 float32

- ``Subscriber``: the pose stream over Cyclone DDS (docs/transport.md, "Python").
- ``read_recording(DIR)``: the frame sets of a recording made by ``mvpctl record``.
- ``read_frames(FILE)``: a frames file written by ``mvpctl predict`` / ``mvpctl track``.

Errors are the exceptions of ``mvpd._errors`` (``mvpd.Error`` and its subclasses), each with
the C++ library's sentence as its message.
"""

import atexit
import threading

from . import _client
from ._errors import (  # noqa: F401  (re-exported)
    CancelledError,
    Error,
    InternalError,
    InvalidInputError,
    IoError,
    NotFoundError,
    ResourceExhaustedError,
    TimedOutError,
    UnavailableError,
)
from ._client import Frame, Person, Skeleton, TrackState, synthetic_frame  # noqa: F401

__all__ = [
    "Subscriber",
    "Frame",
    "Person",
    "Skeleton",
    "TrackState",
    "synthetic_frame",
    "Recording",
    "read_recording",
    "read_frames",
    "Error",
    "InvalidInputError",
    "NotFoundError",
    "IoError",
    "UnavailableError",
    "TimedOutError",
    "ResourceExhaustedError",
    "CancelledError",
    "InternalError",
]


class Subscriber(_client.Subscriber):
    """Receives the pose stream of one rig.

    ``Subscriber(domain=0, topic="mvpd/poses", loopback=False, *, callback=None,
    skeleton_topic="mvpd/skeleton", status_topic="mvpd/status", reliability="best_effort",
    history=1, cyclonedds_xml="", ros2=False, queue=256)``

    A C++ thread takes every frame from DDS as it arrives and queues it (at most ``queue``
    frames; when the consumer falls behind the oldest is dropped and counted in ``dropped``).

    - ``for frame in sub:`` waits for each frame (ends when the subscriber is closed);
      ``sub.next(timeout_s)`` returns the next frame or None after ``timeout_s`` seconds
      (None: no limit). Waits release the GIL; Ctrl-C interrupts them (KeyboardInterrupt).
    - ``callback=fn``: ``fn(frame)`` is called for every frame on a thread the subscriber owns
      (named ``mvpd-subscriber``), until ``close()``; an exception it raises goes to
      ``sys.unraisablehook`` and is counted in ``callback_errors``, and delivery goes on.
      ``next()`` and iteration are then not available.
    - ``sub.skeleton(timeout_s=0)``: the skeleton (joint names, bones), also ``frame.skeleton``.
    - ``sub.status(timeout_s=0)``: the daemon's last PipelineStatus as a dict, or None.
    - ``close()`` (or leaving a ``with`` block) stops and joins the threads; subscribers still
      open at interpreter exit are closed then.
    - ``loopback=True``: all DDS traffic on 127.0.0.1 (as ``mvpctl ... --loopback``).

    Bad options raise ``mvpd.InvalidInputError`` with the sentence the C++ side gives
    (``transport.domain: 300 is out of range 0..232``); a wrong type raises TypeError.
    """

    def __init__(self, domain=0, topic="mvpd/poses", loopback=False, *, callback=None, **options):
        super().__init__(domain, topic, loopback, **options)
        self._callback = callback
        self._thread = None
        if callback is not None:
            if not callable(callback):
                super().close()
                raise TypeError("callback must be callable, not %s" % type(callback).__name__)
            # A daemon thread: one that is still delivering at interpreter exit must not keep
            # the interpreter waiting (the exit handler closes the subscriber, which ends it).
            self._thread = threading.Thread(
                target=super()._deliver_to, args=(callback,), name="mvpd-subscriber", daemon=True
            )
            self._thread.start()

    def next(self, timeout_s=None):
        if self._callback is not None:
            raise InvalidInputError("this mvpd.Subscriber delivers its frames to its callback")
        return super().next(timeout_s)

    def __iter__(self):
        if self._callback is not None:
            raise InvalidInputError("this mvpd.Subscriber delivers its frames to its callback")
        return self

    def close(self):
        super().close()
        thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        state = "closed" if self.closed else "open"
        return "<mvpd.Subscriber %s, %d received, %d dropped>" % (
            state,
            self.received,
            self.dropped,
        )


# Closes the subscribers still open (their C++ threads joined, waiting Python threads woken)
# while the interpreter can still run them down; after this handler CPython finalizes.
atexit.register(_client._close_all)


def _readers():
    # The recording and frames-file readers link OpenCV and the capture module (about 0.2 s to
    # load): loaded on first use, so `import mvpd` for the pose stream stays light.
    from . import _files as module

    return module


def Recording(directory):  # noqa: N802 (a factory that reads like the class it returns)
    """Opens a recording made by ``mvpctl record`` (docs/recording.md).

    Attributes: ``dir``, ``rig``, ``cameras`` (list of dicts: name, width, height,
    pixel_format, codec, file), ``truncation_note``, ``has_checksums``; ``len(rec)`` sets,
    ``rec[i]`` decodes set i, iteration yields every set in order. Errors (missing directory,
    corrupt manifest, index or frame) raise the ``mvpd.Error`` subclass of the C++ reader's
    error with its sentence (file and place).
    """
    return _readers().Recording(directory)


def read_recording(directory):
    """Yields the frame sets of a recording, in order.

    Each ``FrameSet`` has ``index``, ``source_index``, ``stamp_ns``, ``skew_ns``, ``frames``
    (one ``CameraFrame`` per camera: ``camera``, ``seq``, ``device_ts_ns``, ``host_ts_ns``,
    ``image``: uint8 numpy H x W x 3, BGR, or H x W for gray cameras), ``ground_truth_ids`` and
    ``ground_truth_mm`` (P x 15 x 3, the synthetic rigs' persons). The directory is opened (and
    its index checked) by this call; a frame is decoded when its set is reached.
    """
    return iter(_readers().Recording(directory))


def read_frames(path, format=None):  # noqa: A002 (the file's own key name)
    """Reads a frames file of ``mvpctl predict`` / ``mvpctl track`` (docs/evaluation.md).

    Returns a ``FramesFile`` with ``format`` ("panoptic", "shelf" or "campus"), ``num_joints``
    and ``frames``: each with ``frame``, ``stamp_ns`` (None if absent), ``gt`` and ``pred``
    (arrays: ``joints_mm``, ``ids``, ... see docs/transport.md). ``format`` forces the
    protocol as ``mvpctl eval --format`` does. Errors as ``mvpctl eval``'s, same sentence.
    """
    return _readers().read_frames(path, format)

