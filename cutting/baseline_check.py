"""Are the clean campaigns' records draws of the library's baseline?  A two-sample check.

    python3 -m cutting.baseline_check --library cutting/libraries/tiny24 \\
        --loopcheck cutting/loopchecks/tiny24_k1_fresh_shrunk [DIR ...] \\
        [--new-seeds 1025-1036,745-756 --feeds-mm 0.06] --out DIR

The loop's false-alarm rate is calibrated by splitting the library's own seeds, so it is a rate
*given* the library: it cannot see the library's baseline as a whole sitting off the baseline's
true distribution, and then every clean campaign is judged against the same offset.  This check
puts the cuts of loop-check folders' clean campaigns (each one cut of the library baseline's own
spec on a packing of its own; a record of K packings counts as its K parts) beside the library's
baseline rows, per feed and force: count, mean, median, SD and the two-sided Mann-Whitney p
against the library (:mod:`cutting.force_sets` does the same for two sets on one force).  With
``--new-seeds`` it first cuts the baseline (the library's spec) on new seeds at ``--feeds-mm``
(cached by spec hash, as the library's cuts are; ``OUT/new-baseline`` is a library folder of
them), each comma-separated seed range its own group: new seeds in the library's range and
outside it tell a seed-range effect from a low draw of the library.  Writes baseline.md/.json.
No threshold is set here: the p values are descriptive, read beside what was fixed beforehand.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from slipcast.cli_util import main_guard
from slipcast.errors import SpecError

from slipcast.io import load_json_file

from . import force_sets, measured
from .signature_check import CLEAN, campaign_cuts

#: the forces compared, as the library's columns name them (N/mm)
FORCES = force_sets.FORCES
#: the reference group every other is compared with
LIBRARY_GROUP = "library baseline"


def compare(groups, reference=LIBRARY_GROUP):
    """[rows] one per (feed, force, group): n, mean, median, SD and the two-sided Mann-Whitney p
    of the group against *reference* (:func:`cutting.force_sets.compare`, the statistic the
    preregistered tests use).  *groups*: {name: {feed_mm: {force: values}}}."""
    if reference not in groups:
        raise SpecError(f"baseline check: no '{reference}' group to compare with")
    out = []
    for feed in sorted(groups[reference]):
        for force in FORCES:
            ref = [(None, None, v) for v in groups[reference][feed][force]]
            for name, by_feed in groups.items():
                x = list(by_feed.get(feed, {}).get(force, []))
                if len(x) < 2:
                    continue
                c = force_sets.compare([(None, None, v) for v in x], ref)
                out.append({"feed_mm": feed, "force": force, "group": name, "n": c["first"]["n"],
                            "mean_N_per_mm": c["first"]["mean"], "median_N_per_mm": c["first"]["median"],
                            "sd_N_per_mm": float(np.std(x, ddof=1)),
                            "p_vs_reference": None if name == reference else c["p_mann_whitney"]})
    return out


def library_group(rows):
    """{feed: {force: values}} of the library's baseline rows (N/mm)."""
    from .library import BASELINE
    g = {}
    for r in rows:
        if r["arm"] == BASELINE:
            by = g.setdefault(float(r["feed_mm"]), {f: [] for f in FORCES})
            for f in FORCES:
                by[f].append(float(r[f"{f}_N_per_mm"]))
    return g


def clean_records(folder, seen):
    """{feed: {force: values}} of a loop-check folder's clean campaigns, one value per cut (N/mm:
    a record of K packings cut into its K parts, :func:`cutting.force_sets.campaign_parts`); a
    cut whose packing seed is in *seen* (another folder's copy of the same campaign) is skipped,
    and its seed is added to *seen*."""
    camp_root = Path(folder) / "campaigns" / CLEAN
    if not camp_root.is_dir():
        raise SpecError(f"{camp_root}: no clean campaigns (--loopcheck takes a library loop-check folder)")
    g = {}
    for cdir in sorted(p for p in camp_root.iterdir() if p.is_dir()):
        meta = load_json_file(cdir / "campaign.json", f"campaign file of {cdir}")
        if meta.get("steady_only") is not True:
            raise SpecError(f"{cdir / 'campaign.json'}: steady_only is not true: its records hold whole cuts, "
                            f"entry included, and cannot stand beside the library's steady-window means")
        answer = force_sets.campaign_answer(cdir)
        cuts = campaign_cuts(measured.load(cdir), load_json_file(answer, f"answer file of {cdir}"))
        for (_, seed), (feed, _, _, v) in sorted(cuts.items()):     # the campaign read once, both forces
            if seed in seen:
                continue
            seen.add(seed)
            by = g.setdefault(feed, {f: [] for f in FORCES})
            for f, x in zip(FORCES, v):
                by[f].append(float(x))
    return g


def parse_seed_ranges(text, option="--new-seeds"):
    """[(first, last)] of "A-B,C-D"; one line naming *option* otherwise."""
    ranges = []
    for part in str(text).split(","):
        try:
            lo, hi = (int(x) for x in part.split("-"))
        except ValueError:
            raise SpecError(f"{option}: expected FIRST-LAST[,FIRST-LAST...] (got {text!r})") from None
        if lo < 0 or hi < lo:
            raise SpecError(f"{option}: range {part!r} must run from a seed >= 0 up")
        ranges.append((lo, hi))
    return ranges


def interleaved(ranges):
    """The seeds of *ranges* taken in turn, one from each, so a cut stopped part-way leaves
    groups of near-equal size."""
    lists = [list(range(lo, hi + 1)) for lo, hi in ranges]
    out = []
    for i in range(max(len(x) for x in lists)):
        out += [x[i] for x in lists if i < len(x)]
    return out


def cut_new_baseline(design, ranges, feeds_mm, out, log=print):
    """The library's baseline on the new seeds of *ranges* at *feeds_mm* (a library folder in
    *out*; cuts cached by spec hash) -> {range label: {feed: {force: values}}}."""
    from . import library
    from .library import Arm, BASELINE
    new = dataclasses.replace(design, arms=(Arm(BASELINE),), feeds_mm=tuple(feeds_mm),
                              seeds=tuple(interleaved(ranges)))
    rows = library.build(new, out, log=log)
    groups = {}
    for lo, hi in ranges:
        groups[f"new seeds {lo}-{hi}"] = library_group([r for r in rows if lo <= int(r["seed"]) <= hi])
    return groups


def table(rows):
    lines = ["| h mm | force | group | n | mean N/mm | median N/mm | SD N/mm | Mann-Whitney p vs library |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        p = "-" if r["p_vs_reference"] is None else f"{r['p_vs_reference']:.3g}"
        lines.append(f"| {r['feed_mm']:g} | {r['force']} | {r['group']} | {r['n']} | {r['mean_N_per_mm']:.2f} | "
                     f"{r['median_N_per_mm']:.2f} | {r['sd_N_per_mm']:.2f} | {p} |")
    return lines


def _main(argv=None):
    from slipcast.cli_util import OneLineParser
    from slipcast.io import atomic_write_json, atomic_write_text
    from .library import load as load_library
    ap = OneLineParser(prog="cutting.baseline_check")
    ap.add_argument("--library", required=True, help="the effect library whose baseline is checked")
    ap.add_argument("--loopcheck", nargs="+", required=True, metavar="DIR",
                    help="library loop-check folders whose clean campaigns are compared, cut by cut (a campaign "
                         "copied into several folders counts once)")
    ap.add_argument("--new-seeds", default=None, metavar="A-B[,C-D]",
                    help="first cut the library's baseline on these seeds (each range a group)")
    ap.add_argument("--feeds-mm", default=None, help="feeds of the new cuts (default: the library's)")
    ap.add_argument("--out", required=True, help="where baseline.md/.json (and new-baseline/) go")
    args = ap.parse_args(argv)
    design, rows = load_library(args.library)
    groups = {LIBRARY_GROUP: library_group(rows)}
    seen = set()
    for folder in args.loopcheck:                      # every input read before any cut or write
        groups[f"clean records, {folder}"] = clean_records(folder, seen)
    ranges = parse_seed_ranges(args.new_seeds) if args.new_seeds else []
    feeds = design.feeds_mm
    if args.feeds_mm:
        try:
            feeds = tuple(float(f) for f in args.feeds_mm.split(","))
        except ValueError:
            raise SpecError(f"--feeds-mm: expected comma-separated feeds in mm (got {args.feeds_mm!r})") from None
    lib_seeds = {int(r["seed"]) for r in rows}
    if any(lo <= s <= hi for lo, hi in ranges for s in lib_seeds):
        raise SpecError(f"--new-seeds {args.new_seeds}: overlaps the library's own seeds "
                        f"({min(lib_seeds)}-{max(lib_seeds)})")
    out = Path(args.out)
    if ranges:
        groups.update(cut_new_baseline(design, ranges, feeds, out / "new-baseline"))
    result = compare(groups)
    cmd = (f"python3 -m cutting.baseline_check --library {args.library} --loopcheck {' '.join(args.loopcheck)}"
           + (f" --new-seeds {args.new_seeds}" if args.new_seeds else "")
           + (f" --feeds-mm {args.feeds_mm}" if args.feeds_mm else "") + f" --out {args.out}")
    lines = ["# The library's baseline beside clean single-cut records", "",
             f"Library {args.library}: its baseline rows against every clean campaign cut of the loop-check "
             "folders (each one cut of the baseline's own spec on a packing of its own) and, if given, the "
             "baseline cut on new seeds. The p values are descriptive (two-sided Mann-Whitney against the "
             f"library's rows). `{cmd}`", ""] + table(result)
    atomic_write_json(out / "baseline.json", {"library": str(args.library), "loopcheck": args.loopcheck,
                                              "new_seeds": args.new_seeds, "rows": result})
    atomic_write_text(out / "baseline.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


main = main_guard(_main, "cutting.baseline_check")


if __name__ == "__main__":
    raise SystemExit(main())
