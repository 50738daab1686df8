"""The four laboratory tests as one suite -> macro-properties beside a material card."""
from __future__ import annotations

from pathlib import Path

from slipcast import launcher, packing
from slipcast.bond import BondSpec
from slipcast.errors import SpecError
from slipcast.results import read_summary
from .biaxial import BiaxialSpec
from .bending import BendingSpec
from .tension import TensionSpec
from .ucs import UCSSpec

#: loading settings of the suite: masses x 100 and a platen velocity per test.
#: Density scaling f and velocity v enter only through v sqrt(f) (measured: f 25,
#: v 0.025 and f 100, v 0.0125 give identical runs), so halving v is the
#: quasi-static check of both.  Peak change when v is halved once more from
#: these settings, measured at tiny scale (``python3 -m calibration ratecheck``):
#: biaxial -0.54 %, UCS -0.21 %, tension -0.35 %, bending -1.78 % (all < 2 %).
LOADING = {"density_scaling": 100.0}
VELOCITY_BY_TEST = {"biaxial": 0.05, "ucs": 0.0125, "tension": 0.00625, "bending": 0.0125}
DEFAULT_PARAMS = Path(__file__).parent / "params" / "flatjoint.json"
DEFAULT_CARD = Path(__file__).parent / "materials" / "scfs.json"
MACRO_KEYS = ["E_GPa", "nu", "UCS_MPa", "T_MPa", "MOR_MPa", "UCS_over_T", "tensile_crack_fraction_ucs"]


def suite_specs(preset: str, bond: BondSpec, seed: int = 1, loading=None, confining_stress_Pa=1e6):
    """The four test specs; *loading* may override density_scaling and (for all tests) velocity_m_s."""
    comp = packing.preset(preset, "compression", seed)
    beam = packing.preset(preset, "beam", seed)

    def ld(test):
        return {**LOADING, "velocity_m_s": VELOCITY_BY_TEST[test], **(loading or {})}
    return {
        "biaxial": BiaxialSpec(packing=comp, bond=bond, confining_stress_Pa=confining_stress_Pa, **ld("biaxial")),
        "ucs": UCSSpec(packing=comp, bond=bond, **ld("ucs")),
        "tension": TensionSpec(packing=comp, bond=bond, **ld("tension")),
        "bending": BendingSpec(packing=beam, bond=bond, **ld("bending")),
    }


#: YADE processes run side by side by a suite (the launcher's default, see there)
SUITE_WORKERS = launcher.PARALLEL_RUNS
#: longest tests first, so that two workers finish close together
RUN_ORDER = ["ucs", "biaxial", "bending", "tension"]


def run_specs(specs, quiet=True, force=False, workers=SUITE_WORKERS):
    """Run test *specs* (a list, longest first) *workers* at a time (launcher.run_many); return their run dirs."""
    return launcher.run_many(specs, workers=workers, quiet=quiet, force=force)


def load_macro(dirs):
    """Macro-properties from {test name: run dir}."""
    return macro_from({n: read_summary(d).summary for n, d in dirs.items()})


def run_suite(preset, bond, seed=1, loading=None, quiet=True, force=False, only=None, workers=SUITE_WORKERS):
    """Run the tests (cached by spec hash, *workers* at a time); return (macro dict, {test: run dir})."""
    specs = suite_specs(preset, bond, seed, loading)
    names = [n for n in RUN_ORDER if n in specs and (not only or n in only)]
    dirs = dict(zip(names, run_specs([specs[n] for n in names], quiet, force, workers)))
    return load_macro(dirs), dirs


def macro_from(res):
    m = {}
    if "biaxial" in res:
        m["E_GPa"], m["nu"] = res["biaxial"]["E_GPa"], res["biaxial"]["nu"]
    if "ucs" in res:
        m["UCS_MPa"] = res["ucs"]["UCS_MPa"]
        m["E_ucs_GPa"] = res["ucs"]["E_GPa"]
        m["tensile_crack_fraction_ucs"] = res["ucs"]["tensile_crack_fraction"]
    if "tension" in res:
        m["T_MPa"] = res["tension"]["T_MPa"]
    if "bending" in res:
        m["MOR_MPa"] = res["bending"]["MOR_MPa"]
    if "UCS_MPa" in m and "T_MPa" in m:
        m["UCS_over_T"] = m["UCS_MPa"] / m["T_MPa"]
    return m


#: Poisson's ratio of an isotropic solid lies in (-1, 0.5): at 0.5 it is incompressible
#: (bulk modulus infinite), beyond it the elastic energy is not positive definite
POISSON_MAX = 0.5
#: the stiffest solid (diamond) has E ~ 1 200 GPa
E_MAX_GPA = 1200.0
#: no material is stronger than its theoretical strength, ~E/10 (Orowan): a strength target
#: above it is a unit mistake
THEORETICAL_STRENGTH_OVER_E = 0.1
CARD_TARGETS = ("E_GPa", "nu", "UCS_MPa", "T_MPa", "MOR_MPa")


def load_card(path):
    from slipcast.io import load_json_file
    path = Path(path)
    card = load_json_file(path, "material card")
    t = card.get("targets") if isinstance(card, dict) else None
    if not isinstance(t, dict):
        raise SpecError(f"{path}: missing field 'targets'")
    if not t:
        raise SpecError(f"{path}: field 'targets' names no target (any of {', '.join(CARD_TARGETS)})")
    out = {}
    for k, v in t.items():
        if k not in CARD_TARGETS:
            raise SpecError(f"{path}: unknown target 'targets.{k}' (allowed: {', '.join(CARD_TARGETS)})")
        val = v.get("value") if isinstance(v, dict) else v
        if not isinstance(val, (int, float)) or isinstance(val, bool) or not val > 0:
            raise SpecError(f"{path}: field 'targets.{k}.value' must be a positive number (got {val!r})")
        out[k] = float(val)
    if "nu" in out and not out["nu"] < POISSON_MAX:
        raise SpecError(f"{path}: field 'targets.nu.value' must be below {POISSON_MAX} (got {out['nu']:g}): "
                        "an isotropic solid's Poisson's ratio is below 0.5")
    if "E_GPa" in out and not out["E_GPa"] <= E_MAX_GPA:
        raise SpecError(f"{path}: field 'targets.E_GPa.value' must be at most {E_MAX_GPA:g} GPa (got "
                        f"{out['E_GPa']:g}; diamond, the stiffest solid, has ~1 200 GPa)")
    e_mpa = out.get("E_GPa", E_MAX_GPA) * 1e3
    for k in ("UCS_MPa", "T_MPa", "MOR_MPa"):
        if k in out and not out[k] <= THEORETICAL_STRENGTH_OVER_E * e_mpa:
            raise SpecError(f"{path}: field 'targets.{k}.value' = {out[k]:g} MPa is above the theoretical "
                            f"strength E/10 = {THEORETICAL_STRENGTH_OVER_E * e_mpa:g} MPa "
                            f"({'of the card' if 'E_GPa' in out else 'of the stiffest solid'}): a unit mistake?")
    return out


def macro_table(macro, targets):
    """Rows: property, achieved, target, relative error."""
    rows = []
    for k in MACRO_KEYS:
        if k not in macro:
            continue
        tgt = targets.get(k)
        rows.append({"property": k, "achieved": macro[k], "target": tgt,
                     "relative_error": (macro[k] - tgt) / tgt if tgt else None})
    return rows


def run_ensemble(preset, bond, n_seeds, loading=None, only=None):
    """Mean and standard deviation of the macro-properties over packing seeds 1..n."""
    from slipcast.ensemble import mean_std, seeds
    per_seed, dirs = [], {}
    for seed in seeds(n_seeds):
        m, d = run_suite(preset, bond, seed, loading, only=only)
        per_seed.append(m)
        dirs[seed] = {k: str(v) for k, v in d.items()}
    mean, std = mean_std(per_seed)
    return mean, std, dirs
