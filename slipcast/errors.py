"""Exceptions of the toolkit.  Every message is one line."""


class SlipcastError(Exception):
    """Base class: the CLIs print these as one line and exit non-zero."""


class SpecError(SlipcastError, ValueError):
    """A spec, table row or input file is invalid (the message names field and file).

    *field* and *reason*, when given (``spec.require``), let a caller that built the spec
    from user-facing values name the field as the user wrote it (``--feed-mm`` for
    ``feed_m``): the message is then ``<user name> <reason>``."""

    def __init__(self, message, field=None, reason=None):
        super().__init__(message)
        self.field = field
        self.reason = reason


class SimulationError(SlipcastError, RuntimeError):
    """A YADE run failed; the message names the run directory."""
