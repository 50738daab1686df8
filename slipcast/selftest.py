"""Launcher self-test runs: a small real YADE scene that succeeds or fails on purpose.

Used by the tests to show that every failure mode of a YADE process becomes a
SimulationError naming the run directory, and that a run opens no listening socket.
"""
from __future__ import annotations

import dataclasses

from .spec import Spec, require
from .tasks import register

MODES = ("ok", "raise", "nan", "runaway", "exit", "sleep")


@dataclasses.dataclass(frozen=True)
class SelfTestSpec(Spec):
    KIND = "selftest"
    mode: str = "ok"
    steps: int = 100

    def check(self):
        require(self.mode in MODES, "mode", f"must be one of {MODES} (got {self.mode!r})")
        require(self.steps > 0, "steps", "must be > 0")


register(SelfTestSpec, "slipcast.yade.selftest:task")
