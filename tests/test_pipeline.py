"""The one campaign pipeline (cutting.pipeline) on the shipped example campaign, with an
analytic stand-in for the DEM cuts: the CLI, the demo and loop-check all call it."""
import json

import pytest

from cutting import loop, pipeline
from tests.conftest import REPO

EXAMPLE = REPO / "examples" / "synthetic_tiny"


@pytest.fixture
def stand_in(monkeypatch):
    """loop.dem_simulator -> Fc, Ft proportional to the strength scale and the uncut area."""
    made = []

    def dem_simulator(preset, seed=1, **kw):
        count = {"runs": 0}

        def simulate(tests, effects, s):
            count["runs"] += len(tests)
            return {t["test_id"]: {"Fc_N": 900.0 * s * t["feed_mm"] * t["width_mm"] * (1 + 0.01 * seed),
                                   "Ft_N": 300.0 * s * t["feed_mm"] * t["width_mm"], "run_dir": "-"}
                    for t in tests}
        simulate.count = count
        simulate.check = lambda tests: None
        made.append((preset, seed, kw))
        return simulate
    monkeypatch.setattr(loop, "dem_simulator", dem_simulator)
    return made


def test_pipeline_loads_compares_updates_loops_and_reports(stand_in, tmp_path):
    plan = pipeline.plan(EXAMPLE, "tiny", duration_ms=0.1, timestep_safety=1.0, log=lambda *_: None)
    res = pipeline.execute(plan, tmp_path / "loop", max_effects=1, refine_passes=1)
    rep = res["report"]
    assert set(res["reference"]) == {t["test_id"] for t in plan.tests}
    rows, metrics = res["comparison"]
    assert len(rows) == len(plan.tests) and metrics["Fc_mape"] >= 0
    assert rep["settings"]["experiments"] == str(EXAMPLE) and rep["strength_scale"] > 0
    assert res["scatter"] is not None and rep["model_scatter"] == res["scatter"]
    assert {seed for _, seed, _ in stand_in} == {1, 2}          # the loop's own seed and the scatter's second
    saved = json.loads((tmp_path / "loop" / "loop_report.json").read_text())
    assert saved["verdict"] == rep["verdict"]


def test_pipeline_without_scatter(stand_in, tmp_path):
    assert pipeline.plan(EXAMPLE, "tiny", train="S1,S2", log=lambda *_: None).train_ids == {"S1", "S2"}
    plan = pipeline.plan(EXAMPLE, "tiny", scatter_seeds=0, log=lambda *_: None)
    res = pipeline.execute(plan, tmp_path / "loop")
    assert res["scatter"] is None and res["report"]["model_scatter"] is None
