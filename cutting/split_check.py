"""A loop-check at K packings made from the records of a check at a multiple of K: no new cut.

    python3 -m cutting.loopcheck --library cutting/libraries/tiny --packings 1 \\
        --split-from cutting/loopchecks/tiny_k3 --campaigns 12 --out cutting/loopchecks/tiny_k1_split
        [--cases clean edge_radius=60 edge_radius=6.3] [--confirm-seeds 1]

A record of a library loop-check joins its K' cuts' steady windows end to end, one packing
after another (``cutting.synthetic.RECORD_RULE``), and one case's cuts at one feed have steady
windows of one length.  So the record splits into K'/K consecutive parts of K packings each
(:func:`cutting.signature_check.part_edges`, the rule signature_check reads it by), and a part is what
:mod:`cutting.synthetic` would have written for a record of those K packings -- the same cuts,
the same steady windows, white dynamometer noise (its 2 % scale set by the longer record's
mean force instead of the part's: the difference is a fraction of that 2 %).  Part j of every
test of source campaign c makes campaign c x K'/K + j: its tests keep their own packings, so
the derived campaigns are as disjoint from each other as the source's packings, and the cases
stay paired (the clean and effect campaigns of one index hold the same packings).

What this buys: a check's measured cuts serve both designs.  At K = 1 the tiny library's
edge limit is 54 um (K = 3: 21 um), so the same packings test the loop where each record is one
cut, three campaigns per source campaign; the only DEM cuts are the loop's confirmation cuts on
the model seeds.  What it does not: the derived check and its source are not independent of
each other (the same packings), and their packing draws are the source's.

The derived campaign folders (``campaigns/``, ``answers/`` under --out) are regenerated from the
source on every run (so they need not be committed; ``--campaigns-only`` writes them and runs
nothing, for the checks that read a split check's campaigns, e.g. :mod:`cutting.covariance_check`); each result's identity holds its source
campaign's cut hashes and the part, so a changed source is re-scored, an unchanged one is kept.
"""
from __future__ import annotations

from pathlib import Path

from slipcast.errors import SpecError
from slipcast.io import load_json_file
from slipcast.units import M_PER_MIN

from .campaign import load_campaign
from .signature_check import CLEAN, part_edges
from .synthetic import DECLARED_COLUMNS, tests_csv_text


def source_packings(answer, where):
    """K' of a source answer: every test's number of packings (one number, else refused)."""
    seeds = answer.get("packing_seeds")
    if not isinstance(seeds, dict) or not seeds:
        raise SpecError(f"{where}: no 'packing_seeds' (not a library loop-check campaign)")
    ks = {len(v) for v in seeds.values()}
    if len(ks) != 1:
        raise SpecError(f"{where}: tests join different numbers of packings ({sorted(ks)})")
    return ks.pop()


def _read_history(path):
    with open(path) as fh:
        header = fh.readline()
        lines = [ln for ln in fh if ln.strip()]
    return header, lines


def part_rows(src_camp, ans, packings, k_src):
    """The source campaign's tests, each stating its part's record length (cut_length_mm): the
    source's stated length x *packings* / *k_src*, or (a source made before the column) its
    answer's cuts, *packings* x duration x speed (none stated where the answer names no duration:
    a preset's default)."""
    path = Path(src_camp) / "tests.csv"
    rows = load_campaign(path)
    for r in rows:
        extra = sorted(set(r) - set(DECLARED_COLUMNS))
        if extra:
            raise SpecError(f"{path}: test '{r['test_id']}': column '{extra[0]}' is not a synthetic campaign's "
                            f"(declared: {', '.join(DECLARED_COLUMNS)}); a split would drop it")
        if "cut_length_mm" in r:
            r["cut_length_mm"] *= packings / k_src
        elif ans.get("duration_ms") is not None:
            r["cut_length_mm"] = packings * float(ans["duration_ms"]) * r["speed_m_min"] * M_PER_MIN
    return rows


def split_campaign(src_camp, src_answer, part, packings, out_camp, out_answer):
    """Write part *part* (of K'/*packings*) of the source campaign as a campaign of
    *packings* packings per record, and its answer (atomically, answer first)."""
    from slipcast.io import atomic_write_json, atomic_write_text
    src_camp, out_camp = Path(src_camp), Path(out_camp)
    ans = load_json_file(src_answer, "answer file")
    k_src = source_packings(ans, src_answer)
    if k_src % packings:
        raise SpecError(f"--packings {packings}: does not divide the {k_src} packings of {src_answer}'s records")
    n_parts = k_src // packings
    if not 0 <= part < n_parts:
        raise SpecError(f"part {part} of a record of {n_parts} parts")
    meta = load_json_file(src_camp / "campaign.json", "campaign.json")
    rate = float(meta["sample_rate_Hz"])
    files, lengths = {}, {}
    for tid in ans["packing_seeds"]:
        header, lines = _read_history(src_camp / "forces" / f"{tid}.csv")
        edges = part_edges(len(lines), k_src)
        a, b = edges[part * packings], edges[(part + 1) * packings]
        chunk = lines[a:b]
        t0 = float(chunk[0].split(",", 1)[0])
        files[tid] = header + "".join(f"{float(ln.split(',', 1)[0]) - t0:.9e},{ln.split(',', 1)[1]}" for ln in chunk)
        lengths[tid] = len(chunk) / rate
    seeds = {t: v[part * packings:(part + 1) * packings] for t, v in ans["packing_seeds"].items()}
    dirs = {t: v[part * packings:(part + 1) * packings] for t, v in ans["run_dirs"].items()}
    new_ans = dict(ans, campaign=str(out_camp), packing_seeds=seeds, run_dirs=dirs,
                   packing_seed=min(min(v) for v in seeds.values()),
                   split_from={"campaign": str(src_camp), "part": part, "parts": n_parts,
                               "source_packings": k_src})
    tests_text = tests_csv_text(part_rows(src_camp, ans, packings, k_src))    # everything read before a write
    atomic_write_json(out_answer, new_ans)
    atomic_write_json(out_camp / "campaign.json", dict(meta, record_length_s=lengths))
    atomic_write_text(out_camp / "tests.csv", tests_text)
    for tid, text in files.items():
        atomic_write_text(out_camp / "forces" / f"{tid}.csv", text)
    return new_ans


def sources(src_root, case_tag):
    """Sorted source campaign indices of a case that have their clean twin (paired cases)."""
    camp = Path(src_root) / "campaigns"
    ans = Path(src_root) / "answers"

    def have(tag):
        return {int(p.stem[1:]) for p in (ans / tag).glob("c*.json")
                if p.stem[1:].isdigit() and (camp / tag / p.stem).is_dir()}
    idx = have(case_tag)
    return sorted(idx & have(CLEAN)) if case_tag != CLEAN else sorted(idx)


def main(args, log=print):
    """The split loop-check (cutting.loopcheck --library ... --split-from DIR)."""
    from slipcast.cli_util import check_outputs
    from . import gls, library_check as lc, pipeline
    from .library import NO_EXTENSION, load as load_library, resolve_extension
    src = Path(args.split_from)
    if not (src / "campaigns").is_dir() or not (src / "answers").is_dir():
        raise SpecError(f"--split-from {src}: not a library loop-check folder (campaigns/, answers/)")
    lib_dir = Path(args.library)
    extension = resolve_extension(lib_dir, getattr(args, "baseline_extension", None))
    if extension:
        raise SpecError(f"--split-from: the split loop-check models the library's paired seeds alone, and "
                        f"{lib_dir} names the baseline extension {extension}: give --no-baseline-extension")
    design, lib_rows = load_library(lib_dir)
    model = gls.LibraryModel.from_rows(lib_rows)
    rows = lc.design_rows(design, model)
    if args.cases in (None, [lc.AUTO]):
        labels = [CLEAN] + sorted("=".join(p.name.rpartition("_")[::2]) for p in (src / "campaigns").iterdir()
                                  if p.is_dir() and p.name != CLEAN)
    else:
        labels = list(args.cases)
    seeded = next((c for c in labels if "@" in c), None)
    if seeded:
        raise SpecError(f"--cases {seeded}: with --split-from the campaigns are the source's records, "
                        "so a case takes no seed of its own (drop the @SEED)")
    if len(set(labels)) != len(labels):
        raise SpecError(f"--cases names a case twice ({' '.join(labels)})")
    cases, notes, limits = lc.given_cases(model, rows, args.packings, labels, null=lc._null(args))
    plan_parts = {}
    for label, _, _, _ in cases:
        tag = label.replace("=", "_")
        idx = sources(src, tag)
        if not idx:
            raise SpecError(f"--split-from {src}: no campaign of case '{label}' (with its clean twin) to split")
        first = src / "answers" / tag / f"c{idx[0]}.json"
        k_src = source_packings(load_json_file(first, "answer file"), first)
        if k_src % args.packings or k_src == args.packings:
            raise SpecError(f"--packings {args.packings}: must divide, and be smaller than, the {k_src} packings "
                            f"of {src}'s records")
        n_parts = k_src // args.packings
        plan_parts[label] = [(c, j) for c in idx for j in range(n_parts)][:args.campaigns]
    if getattr(args, "campaigns_only", False):
        out = Path(args.out)
        check_outputs(out)
        for label, _, _, _ in cases:
            tag = label.replace("=", "_")
            for c_new, (c_src, part) in enumerate(plan_parts[label]):
                split_campaign(src / "campaigns" / tag / f"c{c_src}", src / "answers" / tag / f"c{c_src}.json",
                               part, args.packings, out / "campaigns" / tag / f"c{c_new}",
                               out / "answers" / tag / f"c{c_new}.json")
            log(f"[splitcheck] {label}: {len(plan_parts[label])} campaign folder(s) written, no loop run")
        return 0
    if args.confirm_seeds > 0:
        notes = notes + lc.keep_notes(model, rows, args.packings, args.confirm_seeds, cases)
    notes = notes + lc.estimate_notes(model, rows, args.packings, cases)
    notes = notes + lc.estimate_scale_note(args)
    if getattr(args, "scale", "linear") != "linear":
        notes = notes + [f"The loop's test runs on the {args.scale} scale (cutting.scale: library and records "
                         "transformed alike; errors in N); the design limits above are the linear scale's."]
    notes = [f"split from {src}: each of its K = {k_src} records gives {n_parts} campaign(s) of K = "
             f"{args.packings} (cutting.split_check); no measured cut is new"] + notes
    out = Path(args.out)
    check_outputs(out)
    h = lc.rows_hash(lib_rows)

    def jobs():                              # campaign-major, as the check it splits
        for c_new in range(max(len(v) for v in plan_parts.values())):
            for label, hidden, _, _ in cases:
                if c_new >= len(plan_parts[label]):
                    continue
                c_src, part = plan_parts[label][c_new]
                tag = label.replace("=", "_")
                src_camp, src_answer = src / "campaigns" / tag / f"c{c_src}", src / "answers" / tag / f"c{c_src}.json"
                ident = lc.identity(h, label, hidden, None, args.packings, args.confirm_seeds, design,
                                    getattr(args, "scale", "linear"), getattr(args, "estimate_scale", None),
                                    null=lc._null(args))
                ident.update(split_from=str(src_camp), part=part,
                             source_run_dirs=load_json_file(src_answer, "answer file").get("run_dirs"))

                def run(label=label, hidden=hidden, tag=tag, c_new=c_new, part=part, src_camp=src_camp,
                        src_answer=src_answer, ident=ident):
                    log(f"[splitcheck] campaign {c_new + 1}/{len(plan_parts[label])}, {label} (part {part} of {src_camp})")
                    camp = out / "campaigns" / tag / f"c{c_new}"
                    split_campaign(src_camp, src_answer, part, args.packings, camp,
                                   out / "answers" / tag / f"c{c_new}.json")
                    plan = pipeline.plan(camp, design.preset, duration_ms=design.duration_ms,
                                         timestep_safety=design.timestep_safety, library=str(lib_dir),
                                         confirm_seeds=args.confirm_seeds, log=log,
                                         test_scale=getattr(args, "scale", "linear"),
                                         estimate_scale=getattr(args, "estimate_scale", None),
                                         baseline_extension=NO_EXTENSION, null=lc._null(args))
                    rep = pipeline.execute(plan, out / "loops" / tag / f"c{c_new}")["report"]
                    return {"identity": ident, **lc.score(hidden, rep)}
                yield label, c_new, ident, run
    lc.score_campaigns(jobs(), cases, notes, args.packings, limits, out,
                       {"campaigns": args.campaigns, "library": str(lib_dir), "split_from": str(src),
                        "test_scale": getattr(args, "scale", "linear"),
                        **({"estimate_scale": args.estimate_scale} if getattr(args, "estimate_scale", None) else {})},
                       getattr(args, "table_only", False))
    return 0
