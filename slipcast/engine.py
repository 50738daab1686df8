"""Advancing a YADE scene from a Python driver loop.

Measured here (tiny packing, 2023.02a): ``O.run(n, True)`` costs ~40 ms per
call on top of the steps (its wait polls), while ``O.step()`` costs ~0.03 ms
per step of Python overhead.  So short chunks step one by one and long ones
use ``O.run``; the break-even is near 1 400 steps.
"""
#: chunk length above which one O.run call is cheaper than repeated O.step
RUN_CHUNK_MIN_STEPS = 1500


def advance(O, n: int):
    if n >= RUN_CHUNK_MIN_STEPS:
        O.run(int(n), True)
    else:
        step = O.step
        for _ in range(int(n)):
            step()


#: name of the hook in __main__'s namespace that the PyRunner calls
HOOK_NAME = "_slipcast_period_hook"


def run_with_hook(O, n: int, every: int, hook):
    """Run n steps in one ``O.run`` call, calling ``hook()`` every *every* steps.

    In 2023.02a PyRunner only accepts a command string, executed in
    ``__main__``'s namespace; the hook function is bound there under
    :data:`HOOK_NAME` for the duration of the call only (no other global
    state).  ``hook`` may call ``O.pause()`` to stop early.  Measured: this
    avoids the ~0.4 ms/step of driving 50-step chunks from Python at quick scale.
    """
    import sys
    from yade.wrapper import PyRunner
    main = sys.modules["__main__"].__dict__
    runner = PyRunner(iterPeriod=int(every), command=HOOK_NAME + "()", label="slipcastHook")
    runner.iterLast = O.iter      # first call after *every* steps, not on the first step
    main[HOOK_NAME] = hook
    O.engines = O.engines + [runner]
    try:
        O.run(int(n), True)
    finally:
        O.engines = [e for e in O.engines if e is not runner and getattr(e, "label", "") != "slipcastHook"]
        main.pop(HOOK_NAME, None)
