"""Bad input, table-driven: every CLI refuses it up front, in one line, with nothing written.

Each case runs a CLI's ``main`` in-process on files made here (and the shipped example
campaign, read only).  It must exit with status 2, print exactly one line on stderr
(no traceback) that contains the case's needle, and leave nothing behind: no ``--out``,
no run under the runs root (SLIPCAST_RUNS, a fresh folder per case), no other file in
the test's folder.  Starting a simulation is itself a failure here: the launcher and the
sweep's row runner are replaced by functions that fail the test, so a case that would
need YADE to be refused fails at once instead of running.  A few cases also run as real
``python3 -m`` processes.
"""
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import REPO

EXAMPLE = REPO / "examples" / "synthetic_tiny"
TESTS_CSV = ("test_id,feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg\n"
             "T1,0.03,120,2.5,5,7\nT2,0.05,120,2.5,5,7\n")
SHIPPED_PARAMS = json.loads((REPO / "calibration" / "params" / "flatjoint.json").read_text())
CARD = json.loads((REPO / "calibration" / "materials" / "scfs.json").read_text())
TABLE = "description kind preset seed sigma_c_Pa\ns20 'tension' 'tiny' 1 20e6\n"
NON_UTF8 = b"test_id,feed_mm\n\xff\xfe\x00bad\n"


def _card(**targets):
    return json.dumps({**CARD, "targets": {**CARD["targets"], **targets}})


def _campaign_folder(root, name, tests=None, forces=None, meta=None, extra=None):
    """A copy of the shipped example campaign with tests.csv, a history or campaign.json changed."""
    d = root / name
    (d / "forces").mkdir(parents=True)
    (d / "campaign.json").write_text(json.dumps({**json.loads((EXAMPLE / "campaign.json").read_text()),
                                                 **(meta or {})}))
    (d / "tests.csv").write_bytes(tests if tests is not None else (EXAMPLE / "tests.csv").read_bytes())
    for p in (EXAMPLE / "forces").glob("*.csv"):
        (d / "forces" / p.name).write_bytes(p.read_bytes())
    for tid, text in (forces or {}).items():
        (d / "forces" / f"{tid}.csv").write_text(text)
    for rel, text in (extra or {}).items():
        (d / rel).write_text(text)


def _stale_library(folder):
    """An effect library whose first row's spec hash is not what the current code builds."""
    from cutting import library
    design = library.LibraryDesign(feeds_mm=(0.03,), arms=(library.Arm("baseline"),), seeds=(1001, 1002, 1003))
    rows = [{"arm": "baseline", "effect": "baseline", "level": 0.0, "unit": "", "feed_mm": 0.03, "seed": s,
             "spec_hash": "0123456789ab", **{c: 1.0 for c in library.COLUMNS[7:]}} for s in design.seeds]
    library.write(design, rows, folder)


def _library_of_current_code(folder):
    """A 3-seed library at h 0.03 mm whose hashes are the current code's (values made up)."""
    from cutting import library
    design = library.LibraryDesign(feeds_mm=(0.03,), arms=(library.Arm("baseline"), library.Arm("edge_radius", 30.0)),
                                   seeds=(1001, 1002, 1003))
    rows = [{"arm": a.name, "effect": a.effect, "level": a.level, "unit": "", "feed_mm": f, "seed": s,
             "spec_hash": sp.hash, **{c: 1.0 + 0.1 * s % 7 for c in library.COLUMNS[7:]}}
            for a, f, s, sp in library.cells(design)]
    library.write(design, rows, folder)


def make_inputs(root: Path):
    """Every input file the cases name, under *root* ({in} in the cases)."""
    root.mkdir()
    (root / "a_dir").mkdir()
    (root / "a_file").write_text("not a folder\n")
    w = lambda name, text: (root / name).write_text(text)  # noqa: E731
    w("camp.csv", TESTS_CSV)
    _stale_library(root / "stale_lib")
    _library_of_current_code(root / "lib_3seeds")
    w("camp_short_row.csv", TESTS_CSV + "T3,0.05,120\n")
    w("camp_id_last_short.csv", "feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg,test_id\n"
                                "0.03,120,2.5,5,7,T1\n0.05,120\n")
    (root / "camp_latin1.csv").write_bytes(NON_UTF8)
    w("camp_unknown_col.csv", TESTS_CSV.replace("clearance_deg", "clearance_deg,colour").replace(",7\n", ",7,red\n"))
    w("camp_dup.csv", TESTS_CSV + "T2,0.1,120,2.5,5,7\n")
    w("camp_nan.csv", TESTS_CSV.replace("0.05,120", "nan,120"))
    w("camp_no_feed.csv", "test_id,speed_m_min,width_mm,rake_deg,clearance_deg\nT1,120,2.5,5,7\n")
    w("camp_empty.csv", "")
    w("camp_big_feed.csv", TESTS_CSV.replace("0.05,120", "5,120"))
    w("camp_cut_order.csv", "test_id,feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg,cut_order\n"
                            "T1,0.03,120,2.5,5,7,0\n")
    w("camp_cut_length.csv", "test_id,feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg,cut_length_mm\n"
                             "T1,0.03,120,2.5,5,7,-0.3\n")
    w("camp_dup_heading.csv", "test_id,feed_mm,feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg\n")
    w("params_empty.json", "{}")
    w("params_no_cohesion.json", json.dumps({k: v for k, v in SHIPPED_PARAMS.items() if k != "cohesion_Pa"}))
    w("params_nan.json", json.dumps(SHIPPED_PARAMS).replace("0.2,", "NaN,", 1))
    w("params_typo.json", json.dumps({**SHIPPED_PARAMS, "cohesion_pa": 1e8}))
    (root / "params_latin1.json").write_bytes(b'{"Ec_Pa": 2.8e10, "_comment": "\xe9"}')
    w("card_nu5.json", _card(nu={"value": 5}))
    w("card_ucs.json", _card(UCS_MPa={"value": 1e30}))
    w("card_inf.json", json.dumps(CARD).replace("32.0", "Infinity", 1))
    w("card_no_targets.json", json.dumps({**CARD, "targets": {}}))
    w("spec_bad.json", json.dumps({"width_m": 1e-3, "height_m": 2e-3, "r_max_m": 1e-6}))
    (root / "spec_latin1.json").write_bytes(b"{\"width_m\": \xff}")
    w("table_ok.table", TABLE)
    w("a_file.table", TABLE)
    w("a_file.table.results", "a file where the results folder goes\n")
    w("table_unquoted.table", TABLE.replace("'tension'", "tension"))
    w("table_negative.table", TABLE.replace("20e6", "-20e6"))
    w("table_unknown.table", TABLE.replace("sigma_c_Pa", "sigma_c"))
    w("table_short.table", TABLE + "s40 'tension' 'tiny'\n")
    w("table_kind.table", TABLE.replace("'tension'", "'shear'"))
    _campaign_folder(root, "exp_latin1", tests=NON_UTF8)
    _campaign_folder(root, "exp_id_last_short", tests=(
        b"feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg,test_id\n0.03,120.0,2.5,5.0,7.0,S1\n0.045,120\n"))
    _campaign_folder(root, "exp_kN", meta={"units": {"force": "kN", "time": "s"}})
    _campaign_folder(root, "exp_rate0", meta={"sample_rate_Hz": 0})
    _campaign_folder(root, "exp_avg_negative", extra={"averages.csv": "test_id,Fc_N,Ft_N\nS1,-1.0,2.0\n"})
    _campaign_folder(root, "exp_avg_unknown", extra={"averages.csv": "test_id,Fc_N,Ft_N\nS7,1.0,2.0\n"})
    _campaign_folder(root, "exp_forces_dir")
    (root / "exp_forces_dir" / "forces" / "S1.csv").unlink()
    (root / "exp_forces_dir" / "forces" / "S1.csv").mkdir()
    # a raw record (not steady_only: the shipped example's records are) that is engaged twice only
    _campaign_folder(root, "exp_quiet", meta={"steady_only": False}, forces={"S1": "time_s,Fc_N,Ft_N\n" + "".join(
        f"{k * 5e-7:.9e},{10.0 if k in (3, 4) else 0.0},0.0\n" for k in range(200))})
    # a record too short to average (refused as it is read, steady_only or not)
    _campaign_folder(root, "exp_short", forces={"S1": "time_s,Fc_N,Ft_N\n" + "".join(
        f"{k * 5e-7:.9e},10.0,5.0\n" for k in range(5))})


IN, OUT = "{in}", "{out}"
CUT = ["run", "--preset", "tiny", "--feed-mm", "0.05", "--speed-m-min", "120", "--out", OUT]
CAMP = ["campaign", "--preset", "tiny", "--out", OUT, "--campaign"]
SYNTH = ["synth", "--preset", "tiny", "--campaign", f"{IN}/camp.csv", "--hidden", "edge_radius=30",
         "--duration-ms", "0.1", "--out", OUT]
LOOP = ["loop", "--preset", "tiny", "--duration-ms", "0.1", "--out", OUT, "--experiments"]
FIT = ["fit", "--preset", "tiny", "--out", OUT]
SWEEP = ["sweep"]

LIB = ["library", "--preset", "tiny", "--out", OUT]

#: (case id, CLI, argv, needle in the one stderr line)
CASES = [
    # ---- the effect library and the loop on it
    ("library-seeds-2", "cutting", LIB + ["--seeds", "2"], "--seeds must be >= 3"),
    ("library-arm-unknown", "cutting", LIB + ["--arms", "baseline,colour=3"], "arm effect 'colour' unknown"),
    ("library-arm-not-a-number", "cutting", LIB + ["--arms", "baseline,edge_radius=big"], "--arms"),
    ("library-no-baseline", "cutting", LIB + ["--arms", "edge_radius=30"], "baseline"),
    ("library-feeds-word", "cutting", LIB + ["--feeds-mm", "thin,thick"], "--feeds-mm"),
    ("library-edge-negative", "cutting", LIB + ["--arms", "baseline,edge_radius=-5"], "edge_radius"),
    ("loop-library-missing", "cutting", LOOP + [str(EXAMPLE), "--library", f"{IN}/a_dir"], "no such library file"),
    ("loop-estimate-scale-without-library", "cutting", LOOP + [str(EXAMPLE), "--estimate-scale", "asinh"],
     "--estimate-scale asinh: the estimate on a scale runs on an effect library; give --library"),
    ("loop-library-from-other-code", "cutting", LOOP + [str(EXAMPLE), "--library", f"{IN}/stale_lib"],
     "a library made by other code"),
    ("loop-library-feed-outside", "cutting", LOOP + [str(EXAMPLE), "--library", f"{IN}/lib_3seeds"],
     "tests.csv: test 'S2': feed 0.06 mm lies outside the effect library's feeds"),
    ("synth-packings-0", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--packings", "0"], "--packings"),
    # ---- cutting run: options
    ("run-speed-1e12", "cutting", CUT[:6] + ["1e12"] + CUT[7:], "P-wave speed"),
    ("run-duration-1e9", "cutting", CUT + ["--duration-ms", "1e9"], "--max-steps"),
    ("run-duration-too-short", "cutting", CUT + ["--duration-ms", "1e-4"], "does not engage"),
    ("run-wear-land-1e6", "cutting", CUT + ["--wear-land-um", "1e6"], "--wear-land-um"),
    ("run-edge-radius-1e7", "cutting", CUT + ["--edge-radius-um", "1e7"], "--edge-radius-um"),
    ("run-edge-radius-negative", "cutting", CUT + ["--edge-radius-um", "-3"], "--edge-radius-um"),
    ("run-feed-5mm", "cutting", CUT[:4] + ["5"] + CUT[5:], "--feed-mm"),
    ("run-feed-negative", "cutting", CUT[:4] + ["-0.1"] + CUT[5:], "--feed-mm"),
    ("run-feed-nan", "cutting", CUT[:4] + ["nan"] + CUT[5:], "--feed-mm"),
    ("run-feed-word", "cutting", CUT[:4] + ["thin"] + CUT[5:], "--feed-mm"),
    ("run-rake-95", "cutting", CUT + ["--rake-deg", "95"], "--rake-deg"),
    ("run-seeds-0", "cutting", CUT + ["--seeds", "0"], "--seeds"),
    ("run-seed-negative", "cutting", CUT + ["--seed", "-1"], "--seed"),
    ("run-max-steps-0", "cutting", CUT + ["--max-steps", "0"], "--max-steps"),
    ("run-mass-scaling-half", "cutting", CUT + ["--mass-scaling", "0.5"], "--mass-scaling"),
    ("run-timestep-safety-3", "cutting", CUT + ["--timestep-safety", "3"], "--timestep-safety"),
    ("run-facing-negative", "cutting", CUT + ["--facing-rmax", "-1"], "--facing-rmax"),
    ("run-friction-5", "cutting", CUT + ["--friction", "5"], "--friction"),
    ("run-preset-huge", "cutting", CUT + ["--preset", "huge"], "--preset"),
    # ---- cutting run: files and output places
    ("run-params-dir", "cutting", CUT + ["--params", f"{IN}/a_dir"], "is a directory"),
    ("run-params-empty", "cutting", CUT + ["--params", f"{IN}/params_empty.json"], "missing field"),
    ("run-params-no-cohesion", "cutting", CUT + ["--params", f"{IN}/params_no_cohesion.json"], "cohesion_Pa"),
    ("run-params-nan", "cutting", CUT + ["--params", f"{IN}/params_nan.json"], "NaN"),
    ("run-params-typo", "cutting", CUT + ["--params", f"{IN}/params_typo.json"], "cohesion_pa"),
    ("run-params-latin1", "cutting", CUT + ["--params", f"{IN}/params_latin1.json"], "not UTF-8"),
    ("run-out-is-file", "cutting", CUT + ["--out", f"{IN}/a_file"], "not a directory"),
    ("run-out-under-file", "cutting", CUT + ["--out", f"{IN}/a_file/sub"], "not a directory"),
    ("run-out-read-only", "cutting", CUT + ["--out", "/proc/slipcast-out"], "cannot write"),
    # ---- cutting campaign
    ("camp-short-row", "cutting", CAMP + [f"{IN}/camp_short_row.csv"], "line 4"),
    ("camp-id-last-short-row", "cutting", CAMP + [f"{IN}/camp_id_last_short.csv"], "2 values for 6 columns"),
    ("camp-latin1", "cutting", CAMP + [f"{IN}/camp_latin1.csv"], "not UTF-8"),
    ("camp-dir", "cutting", CAMP + [f"{IN}/a_dir"], "is a directory"),
    ("camp-missing", "cutting", CAMP + [f"{IN}/nothing.csv"], "not found"),
    ("camp-unknown-column", "cutting", CAMP + [f"{IN}/camp_unknown_col.csv"], "colour"),
    ("camp-duplicate-id", "cutting", CAMP + [f"{IN}/camp_dup.csv"], "duplicate test_id"),
    ("camp-nan", "cutting", CAMP + [f"{IN}/camp_nan.csv"], "NaN"),
    ("camp-no-feed-column", "cutting", CAMP + [f"{IN}/camp_no_feed.csv"], "feed_mm"),
    ("camp-empty-file", "cutting", CAMP + [f"{IN}/camp_empty.csv"], "empty"),
    ("camp-duplicate-heading", "cutting", CAMP + [f"{IN}/camp_dup_heading.csv"], "duplicate column"),
    ("camp-cut-order-0", "cutting", CAMP + [f"{IN}/camp_cut_order.csv"], "cut_order"),
    ("camp-cut-length-negative", "cutting", CAMP + [f"{IN}/camp_cut_length.csv"],
     "camp_cut_length.csv: line 2: column 'cut_length_mm' must be > 0"),
    ("camp-row-feed-5mm-names-file", "cutting", CAMP + [f"{IN}/camp_big_feed.csv"], "camp_big_feed.csv: test 'T2': column 'feed_mm'"),
    ("camp-tests-unknown", "cutting", CAMP + [f"{IN}/camp.csv", "--tests", "T9"], "T9"),
    ("camp-duration-1e9", "cutting", CAMP + [f"{IN}/camp.csv", "--duration-ms", "1e9"], "--duration-ms"),
    ("camp-out-is-file", "cutting", CAMP + [f"{IN}/camp.csv", "--out", f"{IN}/a_file"], "not a directory"),
    # ---- cutting synth
    ("synth-noise-negative", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--noise", "-1"], "--noise"),
    ("synth-rate-negative", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--sample-rate-hz", "-5"], "--sample-rate-hz"),
    ("synth-rate-too-low", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--sample-rate-hz", "1000"], "samples"),
    ("synth-ringing-above-nyquist", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--ringing-hz", "5e6"], "Nyquist"),
    ("synth-drift-5", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--drift-fraction", "5"], "--drift-fraction"),
    ("synth-rng-seed-negative", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--rng-seed", "-1"], "--rng-seed"),
    ("synth-strength-0", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--strength-scale", "0"], "--strength-scale"),
    ("synth-hidden-unknown", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--hidden", "magic=3"], "--hidden"),
    ("synth-hidden-out-of-bounds", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--hidden", "wear_land=1e6"], "bounds"),
    ("synth-answer-read-only", "cutting", SYNTH + ["--answer", "/proc/slipcast-answer.json"], "--answer"),
    ("synth-answer-inside-out", "cutting", SYNTH + ["--answer", OUT + "/answer.json"], "outside"),
    ("synth-answer-is-dir", "cutting", SYNTH + ["--answer", f"{IN}/a_dir"], "is a directory"),
    ("synth-hidden-twice", "cutting", SYNTH + ["--answer", OUT + ".answer.json", "--hidden", "edge_radius=20"], "twice"),
    # ---- cutting loop
    ("loop-train-unknown", "cutting", LOOP + [str(EXAMPLE), "--train", "S9"], "--train"),
    ("loop-train-empty", "cutting", LOOP + [str(EXAMPLE), "--train", ","], "--train"),
    ("loop-scatter-seeds-negative", "cutting", LOOP + [str(EXAMPLE), "--scatter-seeds", "-1"], "--scatter-seeds"),
    ("loop-tests-latin1", "cutting", LOOP + [f"{IN}/exp_latin1"], "not UTF-8"),
    ("loop-id-last-short-row", "cutting", LOOP + [f"{IN}/exp_id_last_short"], "values for 6 columns"),
    ("loop-too-few-engaged", "cutting", LOOP + [f"{IN}/exp_quiet"], "test 'S1': history: too few engaged"),
    ("loop-history-too-short", "cutting", LOOP + [f"{IN}/exp_short"], "S1.csv: history too short to average"),
    ("loop-units-kN", "cutting", LOOP + [f"{IN}/exp_kN"], "'units'"),
    ("loop-sample-rate-0", "cutting", LOOP + [f"{IN}/exp_rate0"], "sample_rate_Hz"),
    ("loop-averages-negative", "cutting", LOOP + [f"{IN}/exp_avg_negative"], "averages.csv: line 2: column 'Fc_N'"),
    ("loop-averages-unknown-test", "cutting", LOOP + [f"{IN}/exp_avg_unknown"], "S7"),
    ("loop-history-is-dir", "cutting", LOOP + [f"{IN}/exp_forces_dir"], "is a directory"),
    ("loop-experiments-missing", "cutting", LOOP + [f"{IN}/nowhere"], "not found"),
    ("loop-experiments-file", "cutting", LOOP + [f"{IN}/a_file"], "not a campaign folder"),
    ("loop-out-read-only", "cutting", LOOP + [str(EXAMPLE), "--out", "/proc/slipcast-loop"], "cannot write"),
    ("loop-duration-1e9", "cutting", LOOP + [str(EXAMPLE), "--duration-ms", "1e9"], "--duration-ms"),
    # ---- calibration
    ("fit-tol-negative", "calibration", FIT + ["--tol", "-1"], "--tol"),
    ("fit-max-evals-negative", "calibration", FIT + ["--max-evals", "-1"], "--max-evals"),
    ("fit-velocity-1e12", "calibration", FIT + ["--velocity-m-s", "1e12"], "P-wave speed"),
    ("fit-velocity-tiny", "calibration", FIT + ["--velocity-m-s", "1e-9"], "--max-steps"),
    ("fit-save-params-dir", "calibration", FIT + ["--save-params", f"{IN}/a_dir"], "--save-params"),
    ("fit-card-nu-5", "calibration", FIT + ["--card", f"{IN}/card_nu5.json"], "0.5"),
    ("fit-card-ucs-1e30", "calibration", FIT + ["--card", f"{IN}/card_ucs.json"], "theoretical strength"),
    ("fit-card-infinity", "calibration", FIT + ["--card", f"{IN}/card_inf.json"], "Infinity"),
    ("fit-card-no-targets", "calibration", FIT + ["--card", f"{IN}/card_no_targets.json"], "no target"),
    ("fit-card-dir", "calibration", FIT + ["--card", f"{IN}/a_dir"], "is a directory"),
    ("run-params-empty-calibration", "calibration", ["run", "--out", OUT, "--params", f"{IN}/params_empty.json"], "missing field"),
    ("run-seed-negative-calibration", "calibration", ["run", "--out", OUT, "--seed", "-2"], "--seed"),
    ("run-out-is-file-calibration", "calibration", ["run", "--out", f"{IN}/a_file"], "not a directory"),
    ("signature-variant-unknown", "calibration", ["signature", "--out", OUT, "--variants", "plain"], "--variants"),
    ("ratecheck-out-read-only", "calibration", ["ratecheck", "--out", "/sys/slipcast-rate"], "cannot write"),
    # ---- slipcast pack / sweep
    ("pack-spec-dir", "slipcast", ["pack", "--out", OUT, "--spec", f"{IN}/a_dir"], "is a directory"),
    ("pack-spec-latin1", "slipcast", ["pack", "--out", OUT, "--spec", f"{IN}/spec_latin1.json"], "not UTF-8"),
    ("pack-spec-bad-value", "slipcast", ["pack", "--out", OUT, "--spec", f"{IN}/spec_bad.json"], "r_max_m"),
    ("pack-seed-negative", "slipcast", ["pack", "--out", OUT, "--seed", "-1"], "--seed"),
    ("pack-out-is-file", "slipcast", ["pack", "--out", f"{IN}/a_file"], "not a directory"),
    ("pack-out-read-only", "slipcast", ["pack", "--out", "/proc/slipcast-pack"], "cannot write"),
    ("pack-runs-root-is-file", "slipcast", ["pack", "--out", OUT], "SLIPCAST_RUNS"),
    ("run-runs-root-is-file", "cutting", CUT, "SLIPCAST_RUNS"),
    ("sweep-workers-0", "calibration", SWEEP + [f"{IN}/table_ok.table", "--workers", "0"], "--workers"),
    ("sweep-scheduler-without-dask", "calibration", SWEEP + [f"{IN}/table_ok.table", "--scheduler", "tcp://127.0.0.1:9"], "--backend dask"),
    ("sweep-table-unquoted", "calibration", SWEEP + [f"{IN}/table_unquoted.table"], "quote strings"),
    ("sweep-table-negative", "calibration", SWEEP + [f"{IN}/table_negative.table"], "sigma_c_Pa"),
    ("sweep-table-unknown-column", "calibration", SWEEP + [f"{IN}/table_unknown.table"], "sigma_c"),
    ("sweep-table-short-row", "calibration", SWEEP + [f"{IN}/table_short.table"], "line 3"),
    ("sweep-table-kind", "calibration", SWEEP + [f"{IN}/table_kind.table"], "'kind'"),
    ("sweep-table-dir", "calibration", SWEEP + [f"{IN}/a_dir"], "is a directory"),
    ("sweep-results-under-file", "calibration", SWEEP + [f"{IN}/a_file.table"], "results folder"),
    ("bench-steps-0", "cutting.bench", ["--out", OUT, "--steps", "0"], "--steps"),
    ("bench-out-is-file", "cutting.bench", ["--out", f"{IN}/a_file"], "not a directory"),
    # ---- demo and loopcheck
    ("demo-campaign-missing", "cutting.demo", ["--out", OUT, "--campaign", f"{IN}/nowhere"], "not found"),
    ("demo-campaign-latin1", "cutting.demo", ["--out", OUT, "--campaign", f"{IN}/exp_latin1"], "not UTF-8"),
    ("demo-out-is-file", "cutting.demo", ["--out", f"{IN}/a_file"], "not a directory"),
    ("demo-library-missing", "cutting.demo", ["--out", OUT, "--library", f"{IN}/a_dir"], "no such library file"),
    ("demo-library-stale", "cutting.demo", ["--out", OUT, "--library", f"{IN}/stale_lib"],
     "a library made by other code"),
    ("demo-confirm-seeds-negative", "cutting.demo", ["--out", OUT, "--confirm-seeds", "-1"], "--confirm-seeds"),
    ("loopcheck-case-unknown", "cutting.loopcheck", ["--out", OUT, "--cases", "magic=1"], "--cases"),
    ("loopcheck-case-twice", "cutting.loopcheck", ["--out", OUT, "--cases", "clean", "clean"], "twice"),
    ("loopcheck-case-seed-without-library", "cutting.loopcheck", ["--out", OUT, "--cases", "clean@3"], "--cases clean@3"),
    ("loopcheck-duration-1e9", "cutting.loopcheck", ["--out", OUT, "--duration-ms", "1e9"], "--duration-ms"),
    ("loopcheck-out-under-file", "cutting.loopcheck", ["--out", f"{IN}/a_file/x"], "not a directory"),
    ("loopcheck-campaign-short-row", "cutting.loopcheck", ["--out", OUT, "--campaign", f"{IN}/camp_short_row.csv"], "line 4"),
    ("loopcheck-library-stale", "cutting.loopcheck", ["--out", OUT, "--library", f"{IN}/stale_lib"], "0123456789ab"),
    ("loopcheck-seeds-into-model", "cutting.loopcheck", ["--out", OUT, "--library", f"{IN}/lib_3seeds",
                                                         "--first-seed", "990"], "--first-seed"),
    ("loopcheck-campaigns-0", "cutting.loopcheck", ["--out", OUT, "--library", f"{IN}/lib_3seeds",
                                                    "--campaigns", "0"], "--campaigns"),
]


def _main_of(cli):
    import importlib
    return importlib.import_module({"slipcast": "slipcast.__main__", "calibration": "calibration.__main__",
                                    "cutting": "cutting.__main__"}.get(cli, cli)).main


def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    """Inputs under tmp/in, a fresh runs root, no simulation allowed, signal handlers restored."""
    from calibration import sweep
    from slipcast import launcher
    inputs = tmp_path / "in"
    make_inputs(inputs)
    runs = tmp_path / "runs"
    runs.mkdir()
    monkeypatch.setenv("SLIPCAST_RUNS", str(runs))

    def no_simulation(*a, **k):
        pytest.fail("a simulation was started for bad input")
    monkeypatch.setattr(launcher, "run", no_simulation)
    monkeypatch.setattr(sweep, "run_row", no_simulation)
    saved = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    yield tmp_path, inputs, runs
    for s, h in saved.items():
        signal.signal(s, h)


def _expand(argv, inputs, out):
    return [a.replace(IN, str(inputs)).replace(OUT, str(out)) for a in argv]


@pytest.mark.parametrize("case,cli,argv,needle", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_refused_up_front(sandbox, capsys, monkeypatch, case, cli, argv, needle):
    tmp, inputs, runs = sandbox
    out = tmp / "out"
    if "runs-root-is-file" in case:       # SLIPCAST_RUNS names a file: no run can be stored
        monkeypatch.setenv("SLIPCAST_RUNS", str(inputs / "a_file"))
    before = _listing(tmp)
    try:
        code = _main_of(cli)(_expand(argv, inputs, out))
    except SystemExit as exc:         # argparse refuses through sys.exit(2)
        code = exc.code
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, (case, code, err)
    assert len(lines) == 1 and "Traceback" not in err, (case, err)
    assert needle in lines[0], (case, needle, lines[0])
    assert not out.exists() and not Path(str(out) + ".answer.json").exists(), case
    assert list(runs.iterdir()) == [], case
    assert _listing(tmp) == before, case


def test_there_are_at_least_fifty_cases_over_every_cli():
    assert len(CASES) >= 50 and len({c[0] for c in CASES}) == len(CASES)
    assert {c[1] for c in CASES} == {"slipcast", "calibration", "cutting", "cutting.demo", "cutting.loopcheck",
                                     "cutting.bench"}


@pytest.mark.parametrize("case", ["run-speed-1e12", "camp-id-last-short-row", "fit-max-evals-negative",
                                  "pack-spec-dir", "demo-out-is-file", "loopcheck-case-unknown",
                                  "sweep-workers-0"])
def test_the_real_entry_points_agree(tmp_path, case):
    """The same refusals through ``python3 -m``: exit 2, one line, nothing written."""
    _, cli, argv, needle = next(c for c in CASES if c[0] == case)
    inputs, out, runs = tmp_path / "in", tmp_path / "out", tmp_path / "runs"
    make_inputs(inputs)
    runs.mkdir()
    r = subprocess.run([sys.executable, "-m", cli] + _expand(argv, inputs, out), cwd=REPO, capture_output=True,
                       text=True, env={**os.environ, "SLIPCAST_RUNS": str(runs)}, timeout=120)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr and needle in r.stderr
    assert not out.exists() and list(runs.iterdir()) == []


class _Reached(Exception):
    """Raised where the first simulation would start."""


GOOD = [
    ("cut", "cutting", CUT), ("cut-seeds", "cutting", CUT + ["--seeds", "2"]),
    ("campaign", "cutting", CAMP + [f"{IN}/camp.csv"]),
    ("synth", "cutting", SYNTH + ["--answer", OUT + ".answer.json"]),
    ("loop", "cutting", LOOP + [str(EXAMPLE), "--train", "S1,S2"]),
    ("calibration-run", "calibration", ["run", "--out", OUT]), ("fit", "calibration", FIT),
    ("signature", "calibration", ["signature", "--out", OUT, "--variants", "shipped"]),
    ("ratecheck", "calibration", ["ratecheck", "--out", OUT]), ("pack", "slipcast", ["pack", "--out", OUT]),
    ("sweep", "calibration", SWEEP + [f"{IN}/table_ok.table"]), ("demo", "cutting.demo", ["--out", OUT]),
    ("loopcheck", "cutting.loopcheck", ["--out", OUT, "--duration-ms", "0.1"]),
    ("bench", "cutting.bench", ["--out", OUT]),
]


@pytest.mark.parametrize("case,cli,argv", GOOD, ids=[g[0] for g in GOOD])
def test_good_input_reaches_the_simulation(sandbox, monkeypatch, capsys, case, cli, argv):
    """The checks refuse nothing a shipped default or example asks for: each command gets as
    far as its first simulation (stopped there)."""
    from calibration import sweep
    from slipcast import launcher
    tmp, inputs, runs = sandbox

    def reached(*a, **k):
        raise _Reached()
    for mod, name in ((launcher, "run"), (launcher, "run_many"), (sweep, "run_row")):
        monkeypatch.setattr(mod, name, reached)
    with pytest.raises(_Reached):
        _main_of(cli)(_expand(argv, inputs, tmp / "out"))
    assert "error" not in capsys.readouterr().err
