"""Does the library's signature hold on the measured packings?  A loop-check's paired view.

    python3 -m cutting.signature_check --library cutting/libraries/tiny --loopcheck cutting/loopchecks/tiny_k3
        [--out DIR]

The loop reads an effect's value off the library's signature: on each model seed, the arm's
cut minus the baseline's.  In a loop-check (:mod:`cutting.library_check`) the clean campaign
c and every effect campaign c are cut on the same measured packings, so the campaigns hold
the same paired difference on packings the model never saw: each effect campaign's cut
minus the clean campaign's cut of that test's packing.  This module sets the two side by
side per effect case, feed and force: n, mean +- standard error, median, the ratio of the
means, and a Mann-Whitney p-value (two-sided; rank-based, as the forces are skewed).  A
campaign side that is systematically smaller than the library's reads as a smaller value in
every campaign, whatever the test does with it.

A record joins its K cuts' steady windows end to end (``cutting.synthetic.RECORD_RULE``);
one case's cuts at one feed have steady windows of one length (to 0.1 % on the tiny library:
the window is set by the tool's geometry, not the packing), so the record splits into K
equal parts, one per packing, in the answer file's seed order.  Only the answer files
(``answers/<case>/c<k>.json``) say which packings a record holds: this is a check of the
loop-check, never an input of the loop.

A signature is a difference of two arms, so a second table says which side moved: each
case's measured cuts themselves (the clean case: every clean campaign's cuts) against the
library's own cuts at that level (the clean case: the baseline arm).

Writes ``signatures.md`` and ``signatures.json`` (atomically) into ``--out`` (default: the
loop-check folder).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from slipcast.cli_util import main_guard
from slipcast.errors import SpecError
from slipcast.io import load_json_file

from . import gls
from .library import BASELINE          # the library arm a clean campaign is cut like

CLEAN = "clean"
FORCES = ("Fc", "Ft")
#: both tables' columns
TABLE_HEAD = ["| case | h mm | level | force | campaign n | campaign | library | campaign / library | p |",
              "|---|---|---|---|---|---|---|---|---|"]


def part_edges(n, k):
    """The k + 1 sample indices that cut a record of n samples into its k packings' equal
    consecutive parts (the one rule of this module and of :mod:`cutting.split_check`)."""
    if k < 1 or n < k:
        raise SpecError(f"a record of {n} samples cannot hold {k} cut(s)")
    return np.linspace(0, n, k + 1).round().astype(int)


def split_record(fc_n, ft_n, k):
    """[k, 2] mean Fc, Ft (N) of a record's k equal consecutive parts."""
    edges = part_edges(len(fc_n), k)
    return np.array([[float(np.mean(fc_n[a:b])), float(np.mean(ft_n[a:b]))] for a, b in zip(edges, edges[1:])])


def campaign_cuts(campaign, answer):
    """{(test_id, seed): (feed_mm, width_mm, cut_order, [Fc, Ft] N/mm)} of one loop-check
    campaign (``cutting.measured.load`` output) and its answer file's dict."""
    seeds = answer.get("packing_seeds")
    if not isinstance(seeds, dict):
        raise SpecError(f"answer of {campaign['folder']}: no 'packing_seeds' (not a loop-check campaign)")
    out = {}
    for t in campaign["tests"]:
        tid = t["test_id"]
        if tid not in campaign["histories"] or tid not in seeds:
            raise SpecError(f"{campaign['folder']}: test '{tid}' has no history or no packing seeds in its answer")
        h = campaign["histories"][tid]
        k = len(seeds[tid])
        parts = split_record(np.asarray(h["Fc_N"], float), np.asarray(h["Ft_N"], float), k)
        for s, v in zip(seeds[tid], parts):
            out[(tid, int(s))] = (float(t["feed_mm"]), float(t["width_mm"]), float(t.get("cut_order", 1)),
                                  v / float(t["width_mm"]))
    return out


def campaign_differences(effect_cuts, clean_cuts, effect, value):
    """{(feed, level): [[dFc, dFt] N/mm per packing]}: each effect cut minus the clean cut of
    the same test and packing (cuts with no clean twin are left out)."""
    out = {}
    for key, (feed, _, order, v) in effect_cuts.items():
        if key not in clean_cuts:
            continue
        level = gls.level_of(effect, value, {"cut_order": order})
        out.setdefault((feed, level), []).append(v - clean_cuts[key][3])
    return {k: np.array(v) for k, v in sorted(out.items())}


def _by_feed_and_level(cut_values, effect, value):
    """{(feed, level): [[Fc, Ft] N/mm]} of campaign cuts (:func:`campaign_cuts` values)."""
    out = {}
    for feed, _, order, v in cut_values:
        level = 0.0 if effect == BASELINE else gls.level_of(effect, value, {"cut_order": order})
        out.setdefault((feed, level), []).append(v)
    return {k: np.array(v) for k, v in sorted(out.items())}


def library_levels(model: gls.LibraryModel, effect, feed, level):
    """[[Fc, Ft] N/mm per model seed]: the library's own cuts at *level* (interpolated between
    its arms as the loop reads them; the baseline for BASELINE)."""
    f = _feed_index(model, feed)
    return (model.base if effect == BASELINE else model.values_at(effect, level))[:, f, :]


def _feed_index(model, feed):
    f = int(np.argmin(np.abs(model.feeds - feed)))
    if abs(model.feeds[f] - feed) > 1e-9:
        raise SpecError(f"feed {feed} mm is not a library feed ({', '.join(f'{x:g}' for x in model.feeds)})")
    return f


def library_differences(model: gls.LibraryModel, effect, feed, level):
    """[[dFc, dFt] N/mm per model seed]: the library interpolated to *level* minus its baseline
    (the model's own reading of the signature, :meth:`cutting.gls.LibraryModel.values_at`)."""
    return library_levels(model, effect, feed, level) - library_levels(model, BASELINE, feed, level)


def _mw_p(a, b):
    from scipy.stats import mannwhitneyu
    return float(mannwhitneyu(a, b, alternative="two-sided").pvalue)


def _stats(x):
    x = np.asarray(x, float)
    se = float(x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else float("nan")
    return {"n": int(len(x)), "mean": float(x.mean()), "se": se, "median": float(np.median(x))}


def compare(model, cases, absolute=False, skip_missing=False):
    """Rows of the comparison: *cases* {label: (effect, value, {(feed, level): diffs})}
    (:func:`load_cases`; *absolute*: its absolute cuts, against the library's own).  A case
    whose effect the library has no arm of is an error, or left out with *skip_missing*."""
    rows = []
    for label, (effect, value, diffs) in cases.items():
        if effect != BASELINE and effect not in model.levels:
            if skip_missing:
                continue
            raise SpecError(f"case {label}: the library has no arm of '{effect}'")
        for (feed, level), d in diffs.items():
            lib = (library_levels if absolute else library_differences)(model, effect, feed, level)
            for j, force in enumerate(FORCES):
                c, m = _stats(d[:, j]), _stats(lib[:, j])
                rows.append({"case": label, "feed_mm": feed, "level": float(level), "force": force,
                             "campaign": c, "library": m,
                             "ratio_of_means": c["mean"] / m["mean"] if m["mean"] else float("nan"),
                             "mann_whitney_p": _mw_p(d[:, j], lib[:, j]) if len(d) > 1 and len(lib) > 1 else float("nan")})
    return rows


def markdown(rows, model, levels=()):
    lines = ["# The library's signature on the measured packings", "",
             f"Paired differences, N/mm: campaign = an effect campaign's cut minus the clean campaign's cut of "
             f"the same test and packing; library = the arm (interpolated to the level) minus the baseline on "
             f"each of its {len(model.seeds)} model seeds. mean +- SE (median); Mann-Whitney p two-sided.", ""]
    lines += TABLE_HEAD + [_row(r, "d", "+") for r in rows]
    if levels:
        lines += ["", "## The cuts themselves", ""] + levels_section(levels, model)
    return lines


def levels_section(levels, model):
    """The text and table of the cuts themselves (:func:`compare` rows with *absolute*)."""
    return (["Which side of a signature moved: each case's measured cuts (clean: every clean campaign's) "
             f"against the library's own cuts at that level on its {len(model.seeds)} model seeds (clean: "
             "the baseline arm), N/mm. mean +- SE (median); Mann-Whitney p two-sided.", ""]
            + TABLE_HEAD + [_row(r) for r in levels])


def _row(r, prefix="", sign=""):
    """One table row of a :func:`compare` row (*prefix* "d", *sign* "+": a difference)."""
    c, m = r["campaign"], r["library"]
    return (f"| {r['case']} | {r['feed_mm']:g} | {r['level']:g} | {prefix}{r['force']} | {c['n']} | "
            f"{c['mean']:{sign}.2f} +- {c['se']:.2f} ({c['median']:{sign}.2f}) | "
            f"{m['mean']:{sign}.2f} +- {m['se']:.2f} ({m['median']:{sign}.2f}) | {r['ratio_of_means']:.2f} | "
            f"{r['mann_whitney_p']:.3g} |")


def read_loopcheck(loopcheck):
    """{case: {campaign: (cuts, answer, answer_path)}}: every campaign of a loop-check folder
    read once (:func:`campaign_cuts` of each, its answer file's dict and path); clean first."""
    from . import measured
    loopcheck = Path(loopcheck)
    camp_root, ans_root = loopcheck / "campaigns", loopcheck / "answers"
    if not (camp_root / CLEAN).is_dir():
        raise SpecError(f"{camp_root / CLEAN}: no clean campaigns to pair with (not a library loop-check folder?)")
    out = {}
    for case_dir in [camp_root / CLEAN] + sorted(p for p in camp_root.iterdir() if p.is_dir() and p.name != CLEAN):
        out[case_dir.name] = {}
        for cdir in sorted(p for p in case_dir.iterdir() if p.is_dir()):
            path = ans_root / case_dir.name / f"{cdir.name}.json"
            answer = load_json_file(path, f"answer file of {cdir}")
            out[case_dir.name][cdir.name] = (campaign_cuts(measured.load(cdir), answer), answer, path)
    return out


def load_cases(loopcheck, absolute=False):
    """{label: (effect, value, {(feed, level): diffs})} of every single-effect case of a
    loop-check folder (a path, or :func:`read_loopcheck`'s result) with a clean twin of the
    same campaign index.  *absolute*: the cuts themselves, {(feed, level): [[Fc, Ft] N/mm]},
    every case and the clean one (as the library's baseline, level 0) on all of its
    campaigns, paired or not."""
    from .synthetic import parse_hidden
    read = loopcheck if isinstance(loopcheck, dict) else read_loopcheck(loopcheck)
    clean = {c: cuts for c, (cuts, _, _) in read[CLEAN].items()}
    out = {}
    if absolute:
        out[CLEAN] = (BASELINE, 0.0, _by_feed_and_level([v for cc in clean.values() for v in cc.values()],
                                                        BASELINE, 0.0))
    for case, campaigns in read.items():
        if case == CLEAN:
            continue
        diffs = {}
        effect = value = None
        for c, (eff_cuts, answer, path) in campaigns.items():
            if not absolute and c not in clean:
                continue
            hidden = answer.get("hidden_effects") or {}
            if len(hidden) != 1:
                raise SpecError(f"{path}: 'hidden_effects' must hold one "
                                f"effect (got {hidden})")
            (effect, value), = parse_hidden([f"{k}={v}" for k, v in hidden.items()], "hidden_effects").items()
            found = (_by_feed_and_level(eff_cuts.values(), effect, value) if absolute
                     else campaign_differences(eff_cuts, clean[c], effect, value))
            for k, d in found.items():
                diffs.setdefault(k, []).extend(d)
        if diffs:
            label = f"{effect}={value:g}"
            out[label] = (effect, value, {k: np.array(v) for k, v in sorted(diffs.items())})
    if not out:
        raise SpecError("no effect case with a clean campaign of the same index"
                        + ("" if isinstance(loopcheck, dict) else f" in {loopcheck}"))
    return out


def _main(argv=None):
    from slipcast.cli_util import OneLineParser
    from slipcast.io import atomic_write_json, atomic_write_text
    from .library import load as load_library, seeds_in_range
    ap = OneLineParser(prog="cutting.signature_check")
    ap.add_argument("--library", required=True, help="the effect library the loop-check ran on")
    ap.add_argument("--loopcheck", required=True, help="a library loop-check folder (campaigns/, answers/)")
    ap.add_argument("--out", default=None, help="where signatures.md/.json go (default: the loop-check folder)")
    ap.add_argument("--cuts-only", action="store_true",
                    help="only the cuts themselves, for the cases the library has arms of (e.g. a baseline-only "
                         "library); writes cuts.md/.json")
    ap.add_argument("--model-seeds", default=None, metavar="FIRST-LAST",
                    help="the library's seeds from FIRST to LAST only (default: all its complete seeds)")
    args = ap.parse_args(argv)
    _, lib_rows = load_library(args.library)
    seeds = None if args.model_seeds is None else seeds_in_range(lib_rows, args.model_seeds)
    model = gls.LibraryModel.from_rows(lib_rows, seeds=seeds)
    # everything read and computed first
    read = read_loopcheck(args.loopcheck)          # every campaign read once, for both tables
    rows = [] if args.cuts_only else compare(model, load_cases(read))
    levels = compare(model, load_cases(read, absolute=True), absolute=True, skip_missing=args.cuts_only)
    if args.cuts_only:
        lines = ["# The cuts themselves against the library's", "",
                 f"Library {args.library}, model seeds {model.seeds[0]}-{model.seeds[-1]} ({len(model.seeds)}); "
                 f"measured cuts of {args.loopcheck}.", ""] + levels_section(levels, model)
    else:
        lines = markdown(rows, model, levels)
    out = Path(args.out or args.loopcheck)
    name = "cuts" if args.cuts_only else "signatures"
    atomic_write_json(out / f"{name}.json", {"library": str(args.library), "loopcheck": str(args.loopcheck),
                                             "model_seeds": list(model.seeds), "rows": rows, "levels": levels})
    atomic_write_text(out / f"{name}.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


main = main_guard(_main, "cutting.signature_check")


if __name__ == "__main__":
    raise SystemExit(main())
