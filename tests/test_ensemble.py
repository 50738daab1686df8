"""Seed-ensemble statistics (pure)."""
import math

import pytest

from slipcast.ensemble import mean_std, seeds


def test_mean_and_sample_std_over_shared_numeric_keys():
    mean, std = mean_std([{"a": 1.0, "b": 2, "flag": True, "name": "x", "c": 1.0},
                          {"a": 3.0, "b": 4, "flag": False, "name": "y"}])
    assert set(mean) == {"a", "b"}                      # c missing in one member, bools and text left out
    assert mean["a"] == 2.0 and std["a"] == pytest.approx(math.sqrt(2.0))
    assert mean_std([{"a": 5.0}])[1]["a"] == 0.0


def test_non_finite_values_are_left_out_and_seeds_are_one_based():
    mean, _ = mean_std([{"a": float("nan"), "b": 1.0}, {"a": 1.0, "b": 3.0}])
    assert "a" not in mean and mean["b"] == 2.0
    assert seeds(3) == [1, 2, 3]
    with pytest.raises(ValueError):
        mean_std([])


@pytest.mark.parametrize("argv", [["calibration", "run", "--preset", "tiny", "--seeds", "0"],
                                  ["cutting", "run", "--preset", "tiny", "--feed-mm", "0.025",
                                   "--speed-m-min", "60", "--seeds", "-2"],
                                  ["calibration", "fit", "--preset", "tiny", "--seeds", "two"]])
def test_both_clis_refuse_a_seed_count_below_one(tmp_path, capsys, argv):
    """One argparse type for --seeds in both CLIs: a one-line error naming the option, exit 2."""
    import importlib
    mod = importlib.import_module(f"{argv[0]}.__main__")
    out = tmp_path / "o"
    with pytest.raises(SystemExit) as exc:
        mod._main(argv[1:] + ["--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1 and "--seeds" in err[0]
    assert not out.exists()
