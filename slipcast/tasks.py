"""Registry of run kinds: kind -> (spec class, task).

The package that owns a kind registers it beside its spec class::

    register(CutSpec, "slipcast.yade.cut:task")

so the core names no kind.  The task is named by a string ("module:function"): its
module imports YADE and is imported only inside the YADE process
(:mod:`slipcast.yade.entry`, which finds it in the run's spec.json).
"""
from __future__ import annotations

import importlib

_KINDS: dict = {}


def register(spec_cls, task: str):
    """Make *spec_cls* (its KIND) a run kind whose task is *task* ("module:function")."""
    if ":" not in task:
        raise ValueError(f"task reference must be 'module:function' (got {task!r})")
    known = _KINDS.get(spec_cls.KIND)
    if known and known[0] is not spec_cls:
        raise ValueError(f"run kind '{spec_cls.KIND}' is already registered by {ref_of(known[0])}")
    _KINDS[spec_cls.KIND] = (spec_cls, task)
    return spec_cls


def kinds() -> dict:
    """{kind: spec class} of every kind registered so far in this process."""
    return {k: v[0] for k, v in _KINDS.items()}


def ref_of(obj) -> str:
    return f"{obj.__module__}:{obj.__qualname__}"


def task_of(spec) -> str:
    """The task reference of *spec*'s kind."""
    if spec.KIND not in _KINDS:
        raise KeyError(f"unknown run kind '{spec.KIND}' (its package registers it: slipcast.tasks.register)")
    return _KINDS[spec.KIND][1]


def load(ref: str):
    """The object a "module:name" reference names."""
    mod, _, name = ref.partition(":")
    return getattr(importlib.import_module(mod), name)
