"""The launcher's self-test run in YADE (the modes: slipcast.selftest)."""
from __future__ import annotations

import os
import time

from slipcast.selftest import SelfTestSpec


def listening_sockets_of_this_process():
    """Inodes of TCP/UDP sockets in LISTEN state (or bound UDP) owned by this process."""
    mine = set()
    for fd in os.listdir("/proc/self/fd"):
        try:
            link = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:["):
            mine.add(link[8:-1])
    listening = []
    for table, state in (("tcp", "0A"), ("tcp6", "0A"), ("udp", "07"), ("udp6", "07")):
        try:
            lines = open(f"/proc/net/{table}").read().splitlines()[1:]
        except OSError:
            continue
        for ln in lines:
            f = ln.split()
            if f[3] == state and f[9] in mine:
                listening.append(f"{table}:{f[1]}")
    return listening


def task(spec: SelfTestSpec, h):
    from yade import utils
    from yade.wrapper import ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop, \
        Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack, \
        NewtonIntegrator
    O = h.O
    O.reset()
    ids = [O.bodies.append(utils.sphere((2.1e-5 * k, 0, 0), 1e-5)) for k in range(3)]
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                                 [Law2_ScGeom_FrictPhys_CundallStrack()]), NewtonIntegrator()]
    O.dt = 1e-9
    if spec.mode == "nan":
        O.bodies[ids[0]].state.pos = (float("nan"), 0, 0)
    if spec.mode == "runaway":
        O.bodies[ids[0]].state.vel = (1e7, 0, 0)
    O.run(spec.steps, True)
    h.progress(O.iter, O.time, "steps", O.iter, 1.0)
    h.check_state(ids, v_max=5000.0)
    if spec.mode == "raise":
        raise ValueError("deliberate failure inside YADE")
    if spec.mode == "exit":
        os._exit(3)
    if spec.mode == "sleep":
        time.sleep(60)
    h.meta(particles=len(ids), steps=int(O.iter), seed=None)
    return {"steps": int(O.iter), "listening_sockets": listening_sockets_of_this_process()}
