"""validation/report.json and report.md: what ran, on which code, with which result."""
from __future__ import annotations

import datetime
import subprocess
from pathlib import Path

from slipcast.io import atomic_write_json, atomic_write_text

HERE = Path(__file__).resolve().parent
REPORT_JSON = HERE / "report.json"
REPORT_MD = HERE / "report.md"


def now_utc():
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def yade_version(run_dirs):
    """YADE's version as the runs' provenance recorded it (else the Debian package's)."""
    from slipcast import results
    seen = set()
    for rel in run_dirs:
        prov = results.provenance(results.runs_root() / rel)
        if prov:
            v = prov.get("yade_version")
            if v:
                seen.add(v)
    if seen:
        return ", ".join(sorted(seen))
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "yade"], capture_output=True, text=True, timeout=10)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def code_kind_versions():
    """KIND_VERSION of every run kind, as the code has it now.  Importing the packages' spec
    modules registers their kinds (slipcast.tasks)."""
    import calibration.suite  # noqa: F401 - registers the laboratory tests
    import cutting.bench  # noqa: F401 - registers bench
    import cutting.cut  # noqa: F401 - registers cut
    import slipcast.pair  # noqa: F401 - registers pair
    import slipcast.selftest  # noqa: F401 - registers selftest
    import validation.rest  # noqa: F401 - registers rest
    from slipcast import tasks
    return {kind: cls.KIND_VERSION for kind, cls in tasks.kinds().items()}


def _fmt(v):
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def render_md(rep):
    lines = ["# Validation report", "",
             "Written by `make validate` (`python3 -m validation`); the physics checks of slipcast at tiny scale.",
             "Commit this file with any change that touches physics.", "",
             f"- status: **{rep['status']}** ({sum(c['passed'] for c in rep['checks'])} of {len(rep['checks'])} "
             f"checks passed{'' if rep['status'] == 'complete' else '; checks not run: ' + ', '.join(rep['not_run'])})",
             f"- git commit: `{rep['git_commit']}`",
             f"- YADE: {rep['yade_version']}",
             f"- run kinds used (KIND_VERSION): " + ", ".join(f"{k} {v}" for k, v in rep["kind_versions"].items()),
             f"- started {rep['started_utc']}, ended {rep['ended_utc']}, workers {rep['workers']}", "",
             "| check | passed | figures | SE (seed to seed) | rule |", "|---|---|---|---|---|"]
    def cell(text):
        return str(text).replace("|", "\\|")
    for c in rep["checks"]:
        figs = "; ".join(f"{k} {_fmt(v)}" for k, v in c["figures"].items() if not k.startswith("per_seed"))
        se = "; ".join(f"{k} {_fmt(v)}" for k, v in (c["se"] or {}).items()) or "single run"
        lines.append(f"| {c['name']} | {'PASS' if c['passed'] else 'FAIL'} | {cell(figs)} | {cell(se)} | {cell(c['rule'])} |")
    lines += ["", "## The checks", ""]
    for c in rep["checks"]:
        import inspect
        lines += [f"### {c['name']}: {'PASS' if c['passed'] else 'FAIL'}", "", inspect.cleandoc(c["why"]), "",
                  f"Seeds {c['seeds']}; {c['wall_s']:.0f} s; commit `{c['git_commit']}`; kinds "
                  + ", ".join(f"{k} {v}" for k, v in c["kind_versions"].items()) + ".", ""]
        per = {k: v for k, v in c["figures"].items() if k.startswith("per_seed")}
        for k, v in per.items():
            lines.append(f"- {k}: {_fmt(v)}")
        if per:
            lines.append("")
    return "\n".join(lines) + "\n"


def write(rep, out_dir=HERE):
    out_dir = Path(out_dir)
    atomic_write_json(out_dir / "report.json", rep)
    atomic_write_text(out_dir / "report.md", render_md(rep))


def stale_kinds(rep, code_versions):
    """[(check, kind, report's version, code's version)] for every kind a check ran at a
    KIND_VERSION older than the code's (or a kind the code no longer has)."""
    out = []
    for c in rep.get("checks", []):
        for kind, v in c.get("kind_versions", {}).items():
            cur = code_versions.get(kind)
            if cur is None or v < cur:
                out.append((c["name"], kind, v, cur))
    return out
