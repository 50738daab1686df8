"""validation/report.json and report.md: what ran, on which code, with which result."""
from __future__ import annotations

import datetime
import json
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
    from slipcast import launcher
    seen = set()
    for rel in run_dirs:
        prov = launcher.runs_root() / rel / "provenance.json"
        if prov.is_file():
            v = json.loads(prov.read_text()).get("yade_version")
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
    """KIND_VERSION of every run kind in slipcast.tasks.TASKS, as the code has it now."""
    from slipcast.tasks import TASKS
    import importlib
    out = {}
    for kind, (mod, cls, _) in TASKS.items():
        out[kind] = getattr(importlib.import_module(mod), cls).KIND_VERSION
    return out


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
