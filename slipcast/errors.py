"""Exceptions of the toolkit.  Every message is one line."""


class SlipcastError(Exception):
    """Base class: the CLIs print these as one line and exit non-zero."""


class SpecError(SlipcastError, ValueError):
    """A spec, table row or input file is invalid (the message names field and file)."""


class SimulationError(SlipcastError, RuntimeError):
    """A YADE run failed; the message names the run directory."""
