"""Sweeps: a yade-batch table row run locally, on a dask LocalCluster and by yade-batch itself (smoke),
and the table parser (unit).  The rows load at 0.05 m/s (a smoke run, not a quasi-static one)."""
import subprocess

import pytest

from calibration import sweep
from slipcast.errors import SpecError
from tests.conftest import REPO

TABLE = """# one tension row, loaded fast (smoke)
description   kind        preset  seed  sigma_c_Pa  velocity_m_s
s40           'tension'   'tiny'  1     40e6        0.05
"""
THREE = """# three rows
description   kind        preset  seed  sigma_c_Pa
s20           'tension'   'tiny'  1     20e6
s40           =           =       =     40e6
s80           =           =       =     80e6
"""


def table(tmp_path, name, text=TABLE):
    p = tmp_path / name
    p.write_text(text)
    return p


def results(p):
    df = sweep.collect(p)
    return dict(zip(df.sigma_c_Pa, df.T_MPa))


def test_parse_table_literals_and_repeats(tmp_path):
    rows = sweep.parse_table(table(tmp_path, "a.table", THREE))
    assert [r["params"]["sigma_c_Pa"] for r in rows] == [20e6, 40e6, 80e6]
    assert rows[2]["params"]["kind"] == "tension" and rows[0]["line"] == 3
    with pytest.raises(SpecError, match="not a literal"):
        sweep.parse_table(table(tmp_path, "b.table", "kind\ntension\n"))


@pytest.mark.smoke
def test_local_dask_and_yade_batch_agree_and_rerun_is_free(tmp_path):
    local = table(tmp_path, "local.table")
    r = sweep.run_table(local, workers=2, backend="local")
    assert r["ran"] == [3] and not r["failed"]
    a = results(local)
    assert list(a) == [40e6] and a[40e6] > 0
    assert sweep.run_table(local)["ran"] == []          # re-run: nothing new
    dask_t = table(tmp_path, "dask.table")
    sweep.run_table(dask_t, workers=2, backend="dask")
    assert results(dask_t) == a                          # the same deterministic run
    batch = table(tmp_path, "batch.table")
    rc = subprocess.run(["yade-batch", "-j", "2", "--job-threads", "1", str(batch),
                         str(REPO / "yade_scripts" / "sweep_row.py")], cwd=tmp_path, capture_output=True,
                        text=True, timeout=600).returncode
    assert rc == 0
    assert results(batch) == a


@pytest.mark.smoke
def test_bad_row_does_not_stop_the_others(tmp_path):
    p = table(tmp_path, "bad.table", TABLE + "bad           =           =       =     -40e6       =\n")
    r = sweep.run_table(p, log=lambda *_: None)
    assert [f[0] for f in r["failed"]] == [4] and r["failed"][0][2].endswith("log.txt")
    df = sweep.collect(p)
    assert sorted(df.line) == [3] and df.attrs["missing_lines"] == [4]
    from pathlib import Path
    assert "sigma_c_Pa" in Path(r["failed"][0][2]).read_text()
