"""The exceptions of the mvpd module: one class per mvpd::ErrorCode (base/result.hpp).

Each carries the C++ side's sentence unchanged as its message (str(e)) and the code as
``e.code``, so a Python program can decide by class and show the same line `mvpctl` shows.
Each also derives from the nearest built-in exception, so ``except FileNotFoundError`` or
``except ValueError`` work as a Python user expects.
"""

import builtins


class Error(Exception):
    """Base class of every error the mvpd module raises."""

    code = "internal"


class InvalidInputError(Error, ValueError):
    """A malformed file, a bad value, a wrong shape: the user must fix something."""

    code = "invalid_input"


class NotFoundError(Error, FileNotFoundError):
    """A file, directory or key that does not exist."""

    code = "not_found"


class IoError(Error, OSError):
    """A read, write or system call failed."""

    code = "io"


class UnavailableError(Error):
    """A device or peer that is gone or busy; retrying may help."""

    code = "unavailable"


class TimedOutError(Error, builtins.TimeoutError):
    """A bounded wait inside the C++ library ran out."""

    code = "timeout"


class ResourceExhaustedError(Error):
    """Out of memory or another finite resource (DDS resources, file descriptors)."""

    code = "resource_exhausted"


class CancelledError(Error):
    """The operation was stopped (a closed subscriber)."""

    code = "cancelled"


class InternalError(Error, RuntimeError):
    """A bug, or a failure of a dependency the library could not classify."""

    code = "internal"


# ErrorCode (in enum order) -> class; python/src/errors.hpp indexes it.
BY_CODE = (
    InvalidInputError,
    NotFoundError,
    IoError,
    UnavailableError,
    TimedOutError,
    ResourceExhaustedError,
    CancelledError,
    InternalError,
)
