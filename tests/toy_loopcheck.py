"""A made-up library loop-check folder (campaigns/, answers/) for the tests of the modules that
read one (cutting.signature_check, cutting.split_check): each test's record joins K constant
parts, one per packing, plus white noise, as cutting.synthetic joins K cuts' steady windows."""
import json

import numpy as np

RATE = 2.0e6
#: samples per cut in a made-up record (a record joins K of them)
PER_CUT = 120


def campaign(root, case, c, tests, seeds, cut_value, hidden, rng_seed=0):
    """Write campaigns/<case>/<c> and answers/<case>/<c>.json: *tests* {id: feed mm}, *seeds*
    {id: [packing seeds]}, *cut_value(feed, seed)* the cut's [Fc, Ft] in N/mm (2.5 mm width)."""
    rng = np.random.default_rng(rng_seed)
    d = root / "campaigns" / case / c
    (d / "forces").mkdir(parents=True)
    lines = ["test_id,feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg,cut_order"]
    lengths = {}
    for tid, feed in tests.items():
        lines.append(f"{tid},{feed},120.0,2.5,5.0,7.0,1")
        vals = np.vstack([np.tile(cut_value(feed, s) * 2.5, (PER_CUT, 1)) for s in seeds[tid]])
        vals = vals + 0.01 * rng.standard_normal(vals.shape)
        t = np.arange(len(vals)) / RATE
        lengths[tid] = len(vals) / RATE
        (d / "forces" / f"{tid}.csv").write_text("time_s,Fc_N,Ft_N\n" + "".join(
            f"{a:.9e},{b!r},{e!r}\n" for a, (b, e) in zip(t, vals)))
    (d / "campaign.json").write_text(json.dumps({"material": "toy", "units": {"force": "N", "time": "s"},
                                                 "sample_rate_Hz": RATE, "steady_only": True, "notes": "",
                                                 "record_length_s": lengths}))
    (d / "tests.csv").write_text("\n".join(lines) + "\n")
    a = root / "answers" / case
    a.mkdir(parents=True, exist_ok=True)
    (a / f"{c}.json").write_text(json.dumps({"hidden_effects": hidden, "packing_seeds": seeds, "rng_seed": 0,
                                             "run_dirs": {t: [f"{case}-{s}" for s in v] for t, v in seeds.items()}}))
