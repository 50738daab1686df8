"""The cut ledger (cutting.ledger): rows back as written, a malformed ledger one line naming
file, line and field, and nothing half-written."""
import pytest

from cutting import ledger
from slipcast.errors import SpecError


def _row(h, fc=1.5, ft=0.25):
    return {"spec_hash": h, "arm": "after", "tests": "A B", "seed": "1001", "Fc_N_per_mm": fc,
            "Ft_N_per_mm": ft, "resumed_from_step": "0", "git_commit": "abc"}


def test_a_ledger_reads_back_what_was_written_and_none_is_empty(tmp_path):
    path = tmp_path / "c0.csv"
    assert ledger.load(path) == {}
    rows = {"h1": _row("h1", 1.0 / 3.0), "h2": _row("h2", -2.0, 7.25)}
    ledger.write(path, rows)
    back = ledger.load(path)
    assert list(back) == ["h1", "h2"]
    assert back["h1"]["Fc_N_per_mm"] == 1.0 / 3.0 and back["h2"]["Ft_N_per_mm"] == 7.25      # exact floats
    assert back["h2"]["tests"] == "A B" and back["h1"]["seed"] == "1001"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("1.5", "fast", 1), r"line 2: column 'Fc_N_per_mm' is not a number"),
    (lambda t: t.replace("0.25", "nan", 1), r"line 2: column 'Ft_N_per_mm' is NaN or infinite"),
    (lambda t: t.replace("spec_hash,", "hash,", 1), r"line 1: cut ledger without the column 'spec_hash'"),
    (lambda t: t + t.splitlines()[1] + "\n", r"line 3: column 'spec_hash': h1 is in the ledger twice"),
    (lambda t: t.replace("h1,", ",", 1), r"line 2: column 'spec_hash' is empty"),
    (lambda t: t.replace(",abc", "", 1), r"line 2: 7 values for 8 columns"),
])
def test_a_malformed_ledger_is_one_line_naming_file_line_and_field(tmp_path, edit, message):
    path = tmp_path / "c0.csv"
    ledger.write(path, {"h1": _row("h1")})
    path.write_text(edit(path.read_text()))
    with pytest.raises(SpecError, match=message) as err:
        ledger.load(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)
