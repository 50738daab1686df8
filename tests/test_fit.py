"""The calibrator: pure logic on a synthetic response (the recovery with YADE is make validate's fit_recovery)."""
import json
import math
import subprocess
import sys

import pytest

from calibration.fit import fit
from slipcast.bond import BondSpec
from tests.conftest import REPO


def synthetic(bond):
    """A smooth made-up response with the physics' first-order dependencies."""
    return {"E_GPa": 0.8 * bond.Ec_Pa / 1e9 * (1 + 0.1 / bond.kn_over_ks),
            "nu": 0.1 + 0.1 * math.log(bond.kn_over_ks),
            "T_MPa": 0.7 * bond.sigma_c_Pa / 1e6,
            "UCS_MPa": 3.0 * (bond.cohesion_Pa / 1e6) ** 0.8 * (bond.sigma_c_Pa / 40e6) ** 0.2}


def test_fit_recovers_synthetic_truth():
    truth = BondSpec(Ec_Pa=35e9, kn_over_ks=2.2, sigma_c_Pa=30e6, cohesion_Pa=250e6)
    card = {k: v for k, v in synthetic(truth).items()}
    res = fit(card, synthetic, BondSpec(), tol=0.01, max_evals=20, log=lambda *_: None)
    assert res["converged"] and res["n_evaluations"] <= 20
    for k in ("Ec_Pa", "kn_over_ks", "sigma_c_Pa", "cohesion_Pa"):
        assert res["params"][k] == pytest.approx(getattr(truth, k), rel=0.05)


def test_each_evaluation_is_reported_as_it_ends():
    seen = []
    res = fit({"T_MPa": 20.0}, synthetic, BondSpec(), tol=0.01, max_evals=20, log=lambda *_: None,
              on_evaluation=lambda h: seen.append(len(h)))
    assert seen == list(range(1, res["n_evaluations"] + 1))


def test_fit_reports_unreachable_target():
    card = {"T_MPa": 20.0, "UCS_MPa": 1e6}     # UCS/T = 5e4: beyond the cohesion bound
    res = fit(card, synthetic, BondSpec(), tol=0.03, max_evals=20, log=lambda *_: None)
    assert not res["converged"] and "UCS_MPa" in res["out_of_reach"]
    assert "out of reach" in res["message"] and res["n_evaluations"] < 20


def test_fit_goes_on_with_the_reachable_targets():
    """nu below what kn/ks >= 1 can give: nu is named out of reach (kn/ks at its bound)
    and E, T, UCS are still brought within tolerance."""
    truth = BondSpec(Ec_Pa=35e9, kn_over_ks=2.2, sigma_c_Pa=30e6, cohesion_Pa=250e6)
    card = dict(synthetic(truth), nu=0.05)          # nu(kn/ks = 1) = 0.1 in the synthetic response
    res = fit(card, synthetic, BondSpec(), tol=0.01, max_evals=20, log=lambda *_: None)
    assert not res["converged"] and list(res["out_of_reach"]) == ["nu"]
    assert "kn_over_ks at its bound" in res["out_of_reach"]["nu"]
    assert res["params"]["kn_over_ks"] == pytest.approx(1.0)
    for t in ("E_GPa", "T_MPa", "UCS_MPa"):
        assert abs(res["relative_errors"][t]) <= 0.01
    assert res["message"].endswith("the other targets within tolerance")


def test_a_target_without_a_parameter_is_reported_not_chased():
    card = {"T_MPa": 20.0, "MOR_MPa": 1e4}           # MOR is not moved by any parameter
    res = fit(card, lambda b: {**synthetic(b), "MOR_MPa": 30.0}, BondSpec(), tol=0.01, max_evals=20,
              log=lambda *_: None)
    assert abs(res["relative_errors"]["T_MPa"]) <= 0.01 and "MOR_MPa" in res["out_of_reach"]
    assert res["n_evaluations"] < 10



def tiny_like(bond):
    """A response shaped on the tiny DEM specimens' first fit steps (kn/ks 1.95 -> 1 lowered T
    by ~20 % and UCS by ~25 % at nearly fixed strengths, and E with it): the strengths also
    follow the stiffness ratio, so the step that takes kn/ks to its bound contaminates every
    other parameter's secant."""
    r = bond.kn_over_ks
    return {"E_GPa": 26.38 * (bond.Ec_Pa / 35.15e9) * (1 - 0.19 / r) / (1 - 0.19 / 1.951),
            "nu": 0.169 + 0.071 * math.log(r),
            "T_MPa": 25.8 * (bond.sigma_c_Pa / 31.96e6) * (r / 1.951) ** 0.35,
            "UCS_MPa": 340.7 * (bond.cohesion_Pa / 129.8e6) ** 0.8 * (r / 1.951) ** 0.45}


def test_a_bound_that_changes_the_other_slopes_does_not_end_the_fit():
    """nu out of reach (above nu(kn/ks = 1)): the fit must bound the contaminated secants, start
    the stall count afresh at the bound and bring E, T, UCS within tolerance there (the old
    fitter took a x3 step in sigma_c, T +144 %, and gave up after four evaluations)."""
    start = BondSpec(Ec_Pa=35.15e9, kn_over_ks=1.951, sigma_c_Pa=31.96e6, cohesion_Pa=129.8e6)
    card = {"E_GPa": 32.0, "nu": 0.16, "T_MPa": 25.0, "UCS_MPa": 300.0}
    res = fit(card, tiny_like, start, tol=0.03, max_evals=20, log=lambda *_: None)
    assert list(res["out_of_reach"]) == ["nu"] and res["params"]["kn_over_ks"] == pytest.approx(1.0)
    for t in ("E_GPa", "T_MPa", "UCS_MPa"):
        assert abs(res["relative_errors"][t]) <= 0.03, res["relative_errors"]
    assert res["message"].endswith("the other targets within tolerance")


def test_the_message_never_says_within_tolerance_when_nothing_is():
    card = {"T_MPa": 20.0, "MOR_MPa": 1e4}
    res = fit(card, lambda b: {"T_MPa": 5.0, "MOR_MPa": 30.0}, BondSpec(), tol=0.01, max_evals=10,
              log=lambda *_: None)                     # T does not answer its parameter: stalls
    assert "T_MPa" in res["out_of_reach"] and "within tolerance" not in res["message"]


def test_a_target_that_stalls_at_the_noise_still_counts_in_the_choice():
    """Scripted responses (errors of E, T per evaluation): T stalls just above the tolerance.
    The set returned must be the best over both (evaluation 2), not the one with the best E
    and a T three times worse (evaluation 3), which is what dropping T from the score gave."""
    errs = [(0.10, 0.10), (0.01, 0.035), (0.002, 0.09), (0.02, 0.06), (0.015, 0.05), (0.02, 0.05)]
    calls = []

    def scripted(bond):
        e, t = errs[min(len(calls), len(errs) - 1)]
        calls.append(bond)
        return {"E_GPa": 32.0 * (1 + e), "T_MPa": 25.0 * (1 + t)}
    res = fit({"E_GPa": 32.0, "T_MPa": 25.0}, scripted, BondSpec(), tol=0.03, max_evals=6, log=lambda *_: None)
    assert res["best_evaluation"] == 2 and "T_MPa" in res["out_of_reach"]
