"""python3 -m validation [--workers N] [--only NAME] [--list] [--out DIR]

Runs the physics checks (validation/checks.py) in order, printing each one's
figures, standard errors and pass rule, and rewrites report.json / report.md
after every check (status "partial" until the last one has run).  ``--only``
runs one check and merges it into the existing report (each check records
the commit and kind versions it ran with).  Exit status 1 when a check failed.
"""
import argparse
import sys
from pathlib import Path

from slipcast import launcher
from . import checks, report


def _print(c):
    print(f"== {c['name']}: {'PASS' if c['passed'] else 'FAIL'}  ({c['wall_s']:.0f} s, seeds {c['seeds']})")
    for k, v in c["figures"].items():
        print(f"   {k:<40} {report._fmt(v)}" + (f"  +- {report._fmt(c['se'][k])} (SE)" if c["se"] and k in c["se"] else ""))
    print(f"   rule: {c['rule']}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="validation", description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2, help="YADE processes side by side (default 2)")
    ap.add_argument("--only", choices=list(checks.CHECKS), default=None, help="run one check")
    ap.add_argument("--list", action="store_true", help="list the checks and exit")
    ap.add_argument("--out", default=str(report.HERE), help="report folder (default validation/)")
    args = ap.parse_args(argv)
    if args.list:
        for name, fn in checks.CHECKS.items():
            print(f"{name:<28} {' '.join((fn.__doc__ or '').strip().split(chr(10) * 2)[0].split())}")
        return 0
    if args.workers < 1:
        ap.error("--workers must be >= 1")
    out = Path(args.out)
    names = [args.only] if args.only else list(checks.CHECKS)
    rep = {"status": "partial", "git_commit": launcher.git_commit(), "started_utc": report.now_utc(),
           "workers": args.workers, "checks": []}
    if args.only and (out / "report.json").is_file():
        import json
        old = json.loads((out / "report.json").read_text())
        rep["checks"] = [c for c in old.get("checks", []) if c["name"] != args.only and c["name"] in checks.CHECKS]
    rep["not_run"] = [n for n in checks.CHECKS if n not in {c["name"] for c in rep["checks"]}]
    ctx = checks.Context(workers=args.workers)

    def finish():
        order = list(checks.CHECKS)
        rep["checks"].sort(key=lambda c: order.index(c["name"]))
        kinds = {}
        for c in rep["checks"]:
            for k, v in c["kind_versions"].items():
                kinds[k] = min(v, kinds.get(k, v))
        rep["kind_versions"] = dict(sorted(kinds.items()))
        rep["yade_version"] = report.yade_version([r for c in rep["checks"] for r in c["runs"]])
        rep["ended_utc"] = report.now_utc()
        rep["all_passed"] = all(c["passed"] for c in rep["checks"]) and not rep["not_run"]
        report.write(rep, out)
    for name in names:
        print(f"-- {name} ...", flush=True)
        commit = launcher.git_commit()
        c = checks.run_check(name, ctx)
        c["git_commit"] = commit
        rep["checks"].append(c)
        rep["not_run"].remove(name)
        if not rep["not_run"]:
            rep["status"] = "complete"
        finish()
        _print(c)
    finish()
    failed = [c["name"] for c in rep["checks"] if not c["passed"]]
    print(f"validation: {len(rep['checks']) - len(failed)} of {len(rep['checks'])} passed"
          + (f"; failed: {', '.join(failed)}" if failed else "") + f"; report {out / 'report.md'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
