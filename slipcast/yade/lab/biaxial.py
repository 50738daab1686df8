"""The biaxial test in YADE (what it measures and how: calibration.biaxial)."""
from __future__ import annotations


from ..specimen import boundary_material
from calibration.biaxial import COLUMNS, BiaxialSpec, analyse
from .common import finish, make_specimen, load_until_failure, write_outputs

SERVO_ALPHA = 1.0
#: steps between servo updates
SERVO_EVERY = 10
#: integral gain per servo call, as a fraction of the proportional gain
SERVO_INTEGRAL = 0.2
SERVO_VMAX_FACTOR = 20.0
CONSOLIDATION_TOL = 0.01
#: records (monitor periods) over which the wall stress is averaged when the servo
#: error is reported: a single wall carries ~20 contacts at tiny scale, so its
#: instantaneous stress jitters by a few % around a well-held mean
SERVO_REPORT_WINDOW = 10
#: consolidation gives up after this many monitor periods (reported, not silent)
CONSOLIDATION_MAX_PERIODS = 2000


def _wall_stiffness(O, wid):
    k = 0.0
    for i in O.interactions.withBody(wid):
        if i.isReal:
            k += i.phys.kn
    return k


def _servo(O, walls, t, S, vmax_servo):
    """servo(walls_axes, target): the walls' velocities for the target stress (module doc of
    calibration.biaxial: proportional gain plus an integral term, clamped to *vmax_servo*)."""
    left, right, bot, top = walls
    integral = {}

    def pos(b, ax):
        return O.bodies[b].state.pos[ax]

    def servo(walls_axes, target):
        W, H = pos(right, 0) - pos(left, 0), pos(top, 1) - pos(bot, 1)
        for wid, ax, sign, length in walls_axes:
            f = O.forces.f(wid)[ax] * sign        # > 0: particles push the wall outward
            sig = f / (length(W, H) * t)
            k = _wall_stiffness(O, wid)
            if k > 0:
                g = SERVO_ALPHA * length(W, H) * t / (k * S * O.dt)
                e = sig - target
                integral[wid] = max(-vmax_servo, min(vmax_servo, integral.get(wid, 0.0) + SERVO_INTEGRAL * g * e))
                v = g * e + integral[wid]
            else:
                v = -vmax_servo   # no contact: close in
            v = max(-vmax_servo, min(vmax_servo, v))
            vel = [0.0, 0.0, 0.0]
            vel[ax] = sign * v
            O.bodies[wid].state.vel = vel
    return servo


def task(spec: BiaxialSpec, h):
    from yade import utils
    O = h.O
    pk, sc = make_specimen(spec, h)
    E_voigt = sc.bond_voigt_modulus()
    xmin, xmax, ymin, ymax = sc.extent()
    mat = boundary_material(O, 0.0, spec.bond.young_Pa)
    left = O.bodies.append(utils.wall((xmin, 0, 0), 0, material=mat))
    right = O.bodies.append(utils.wall((xmax, 0, 0), 0, material=mat))
    bot = O.bodies.append(utils.wall((0, ymin, 0), 1, material=mat))
    top = O.bodies.append(utils.wall((0, ymax, 0), 1, material=mat))
    t, s0 = sc.thickness_m, spec.confining_stress_Pa
    S = min(SERVO_EVERY, spec.monitor_period)
    pos = lambda b, ax: O.bodies[b].state.pos[ax]

    def stresses():
        W, H = pos(right, 0) - pos(left, 0), pos(top, 1) - pos(bot, 1)
        sl = 0.5 * (O.forces.f(right)[0] - O.forces.f(left)[0]) / (H * t)
        sa = 0.5 * (O.forces.f(top)[1] - O.forces.f(bot)[1]) / (W * t)
        return W, H, sa, sl

    servo = _servo(O, (left, right, bot, top), t, S, SERVO_VMAX_FACTOR * spec.velocity_m_s)

    lateral = [(right, 0, 1.0, lambda W, H: H), (left, 0, -1.0, lambda W, H: H)]
    axial = [(top, 1, 1.0, lambda W, H: W), (bot, 1, -1.0, lambda W, H: W)]
    # phase 1: isotropic consolidation to sigma_0
    state = {"consolidated": False}

    def is_consolidated():
        W, H, sa, sl = stresses()
        state["consolidated"] = abs(sa - s0) < CONSOLIDATION_TOL * s0 and abs(sl - s0) < CONSOLIDATION_TOL * s0
        return state["consolidated"]
    sc.run_periods(is_consolidated, every=S, hook=lambda: servo(lateral + axial, s0),
                   max_periods=CONSOLIDATION_MAX_PERIODS)
    consolidated = state["consolidated"]
    for w in (top, bot):
        O.bodies[w].state.vel = (0, 0, 0)
    O.bodies[top].state.vel = (0, -spec.velocity_m_s, 0)
    W0, H0 = pos(right, 0) - pos(left, 0), pos(top, 1) - pos(bot, 1)
    cracks_before = sc.monitor.n_total

    def measure():
        W, H, sa, sl = stresses()
        ea, el = (H0 - H) / H0, (W - W0) / W0
        return {"step": O.iter, "time_s": O.time, "axial_strain": ea, "lateral_strain": el,
                "volumetric_strain": ea - el, "axial_stress_Pa": sa, "lateral_stress_Pa": sl,
                "deviatoric_stress_Pa": sa - sl}

    rows = load_until_failure(sc, h, spec, measure, lambda r: r["axial_strain"], "deviatoric_stress_Pa",
                              every=S, hook=lambda: servo(lateral, s0))
    write_outputs(h, rows, COLUMNS, sc, f"biaxial compression (sigma_0 = {s0 / 1e6:g} MPa)", "axial_strain",
                  "deviatoric_stress_Pa", "axial strain", "deviatoric stress (MPa)")
    return {**finish(h, spec, sc), **analyse(rows, s0, SERVO_REPORT_WINDOW), "consolidated": consolidated,
            "E_voigt_GPa": E_voigt / 1e9, "cracks_during_consolidation": cracks_before}
