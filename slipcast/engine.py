"""Advancing a YADE scene from Python.

Measured here (2023.02a, module mode): ``O.run(n, True)`` costs ~40 ms per
call on top of the steps (its wait polls).  Long runs are therefore one
``O.run`` with a PyRunner hook (:func:`run_with_hook`), which also stops the
run when the hook raises; :func:`advance` is kept for short set-up phases.
(A tiny UCS test driven by 50-step ``O.step`` loops and by one O.run gave the
same UCS to 4 digits and the same speed within machine noise, 1.6-1.7e6
particle-steps/s.)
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
    raised = []

    def guarded():
        # an exception inside a PyRunner is printed by YADE and the run goes on:
        # stop the run instead and re-raise it here
        try:
            hook()
        except BaseException as exc:        # noqa: BLE001 - re-raised below
            raised.append(exc)
            O.pause()
    main[HOOK_NAME] = guarded
    O.engines = O.engines + [runner]
    try:
        O.run(int(n), True)
    finally:
        O.engines = [e for e in O.engines if e is not runner and getattr(e, "label", "") != "slipcastHook"]
        main.pop(HOOK_NAME, None)
    if raised:
        raise raised[0]
