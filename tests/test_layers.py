"""The layers of docs/architecture.md, read from the code's imports (text, no import run):
only slipcast/yade/ imports YADE; the core names no application; nothing outside the YADE
side imports it (the launcher starts it by a path); inside it, no process is started."""
import ast

import pytest

from tests.conftest import REPO

CORE = sorted(p for p in (REPO / "slipcast").glob("*.py") if p.name != "__main__.py")
APPLICATIONS = ("calibration", "cutting", "validation")


def imported(path):
    """Every module name *path* imports (absolute; relative imports resolved)."""
    pkg = ".".join(path.relative_to(REPO).with_suffix("").parts[:-1])
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = pkg.rsplit(".", node.level - 1)[0] if node.level > 1 else pkg
            mod = (base + "." + (node.module or "")).strip(".") if node.level else node.module
            out.add(mod)
            out |= {f"{mod}.{a.name}" for a in node.names}
    return out


def sources(*tops):
    return [p for t in tops for p in sorted((REPO / t).rglob("*.py"))]


def _is(name, prefix):
    return name == prefix or name.startswith(prefix + ".")


@pytest.mark.parametrize("path", sources("slipcast", *APPLICATIONS), ids=lambda p: str(p.relative_to(REPO)))
def test_only_the_yade_side_imports_yade(path):
    inside = (REPO / "slipcast" / "yade") in path.parents
    names = imported(path)
    if not inside:
        assert not any(_is(n, "yade") for n in names), "imports YADE outside slipcast/yade"
        assert not any(_is(n, "slipcast.yade") for n in names), "imports the YADE side (go through the launcher)"
    else:
        assert not any(_is(n, "slipcast.launcher") or _is(n, "subprocess") for n in names), \
            "the YADE side starts no process"


@pytest.mark.parametrize("path", CORE, ids=lambda p: p.name)
def test_the_core_names_no_application(path):
    names = imported(path)
    assert not any(_is(n, a) for n in names for a in APPLICATIONS)


def test_every_task_is_on_the_yade_side():
    from validation.report import code_kind_versions
    from slipcast import tasks
    code_kind_versions()                     # imports every owner, so every kind is registered
    for kind, (_, ref) in tasks._KINDS.items():
        assert ref.startswith("slipcast.yade."), (kind, ref)
