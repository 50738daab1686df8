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
