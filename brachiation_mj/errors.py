"""Specific error types; each is a ValueError (or OSError) so callers may catch broadly."""


class BrachiationError(Exception):
    """Base class of every error raised on purpose by brachiation_mj."""


class ParameterError(BrachiationError, ValueError):
    """A physical parameter is invalid (names the field and the value)."""


class StateError(BrachiationError, ValueError):
    """A state, torque or time array has the wrong shape or non-finite entries."""


class ModelFileError(BrachiationError, ValueError):
    """The MJCF model file is missing, malformed or lacks a required element."""


class TrajectoryFileError(BrachiationError, ValueError):
    """A saved trajectory file is unreadable or malformed."""


class OutputPathError(BrachiationError, OSError):
    """An output path cannot be written: it is inside a file, in a folder that cannot be
    written, or a file where a folder goes (or the other way round). Raised before any work."""


class RenderBackendError(BrachiationError, RuntimeError):
    """No offscreen OpenGL backend works (names the missing Debian packages)."""
