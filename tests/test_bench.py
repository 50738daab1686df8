"""make bench's YADE task on the tiny preset: it measures what it says it measured."""

import pytest

from cutting.cut import CutSpec
from slipcast import launcher
from slipcast.results import read_summary
from cutting.bench import BenchSpec
from slipcast.errors import SpecError


@pytest.mark.smoke
@pytest.mark.parametrize("threads", [1, 2])
def test_bench_reports_the_settings_it_ran(threads):
    spec = BenchSpec(preset="tiny", mode="toolkit", steps=400, warmup_steps=10, threads=threads)
    d = launcher.run(spec, quiet=True, profile=launcher.YadeProfile(threads=threads))
    s = read_summary(d).summary
    assert s["threads"] == threads                      # YADE's own O.numThreads
    assert s["monitor_period"] == CutSpec.monitor_period
    assert s["steps"] == 400 and s["particle_steps_per_s"] > 0


def test_bench_refuses_zero_threads():
    with pytest.raises(SpecError, match="threads"):
        BenchSpec(threads=0)


@pytest.mark.smoke
def test_bench_refuses_a_thread_count_its_process_does_not_run():
    from slipcast.errors import SimulationError
    spec = BenchSpec(preset="tiny", mode="toolkit", steps=200, warmup_steps=10, threads=2)
    with pytest.raises(SimulationError, match="threads"):
        launcher.run(spec, quiet=True, profile=launcher.YadeProfile(threads=1))
