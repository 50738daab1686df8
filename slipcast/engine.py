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
