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
HOOK_LABEL = "slipcastHook"
#: wall time of one O.run call of run_with_hook: between calls the run can checkpoint and
#: notice a stop request (Python signal handlers run only between calls); ~40 ms per call
#: (module doc) is < 2 % of it
CHUNK_WALL_S = 2.0
#: longest chunk, in steps (bounds the first chunk's wall time before its speed is known)
CHUNK_MAX_STEPS = 200_000


def run_with_hook(O, n: int, every: int, hook, between=None, grid=None):
    """Run n steps, calling ``hook()`` every *every* steps; return the steps run.

    In 2023.02a PyRunner only accepts a command string, executed in
    ``__main__``'s namespace; the hook function is bound there under
    :data:`HOOK_NAME` for the duration of the call only (no other global
    state).  ``hook`` may call ``O.pause()`` to stop early.  Measured: this
    avoids the ~0.4 ms/step of driving 50-step chunks from Python at quick scale.

    The steps run as O.run calls of ~:data:`CHUNK_WALL_S` each; ``between()``
    (if given) is called after each one with the simulation stopped -- where a
    checkpoint is saved, or :class:`slipcast.checkpoint.Stopped` raised.  A
    scene restored from a checkpoint saved there already holds the PyRunner
    (label :data:`HOOK_LABEL`) with its step count: it is reused, so the hook
    keeps its cadence across a resume.

    ``grid = (origin, G)``: no O.run call crosses a step origin + k G, and
    ``between(on_grid)`` is told whether the run stands on one (where a run
    that checkpoints deterministically saves; see slipcast.yade.cut).  Without a
    grid ``between()`` takes no argument.

    One function on purpose: the PyRunner and the hook in ``__main__`` must be removed in
    the ``finally`` of the frame that installed them, whatever the chunk loop raised.
    """
    import sys
    import time
    from yade.wrapper import PyRunner
    main = sys.modules["__main__"].__dict__
    found = [e for e in O.engines if getattr(e, "label", "") == HOOK_LABEL]
    if found:
        runner = found[0]
    else:
        runner = PyRunner(iterPeriod=int(every), command=HOOK_NAME + "()", label=HOOK_LABEL)
        runner.iterLast = O.iter      # first call after *every* steps, not on the first step
        O.engines = O.engines + [runner]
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
    start, chunk = O.iter, max(1, min(int(every), int(n)))
    try:
        while O.iter - start < n:
            k = min(chunk, n - (O.iter - start))
            if grid:
                origin, G = grid
                k = min(k, G - (O.iter - origin) % G)
            before, t0 = O.iter, time.monotonic()
            O.run(int(k), True)
            if raised or O.iter - before < k:     # the hook stopped the run
                break
            wall = time.monotonic() - t0
            chunk = int(min(CHUNK_MAX_STEPS, max(1, k * CHUNK_WALL_S / wall) if wall > 0 else 2 * k))
            if between and O.iter - start < n:
                if grid:
                    between((O.iter - grid[0]) % grid[1] == 0)
                else:
                    between()
    finally:
        O.engines = [e for e in O.engines if e is not runner and getattr(e, "label", "") != HOOK_LABEL]
        main.pop(HOOK_NAME, None)
    if raised:
        raise raised[0]
    return O.iter - start
