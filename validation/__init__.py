"""The physics checks of slipcast (``make validate``, ``python3 -m validation``).

These are validation runs, not unit tests: seed ensembles of tiny cuts, the
laboratory suite, the rate check and the flat-joint signature, each printing
its measured figures, its seed-to-seed standard error where it is an ensemble
and its pass rule.  The report (``validation/report.md`` and ``report.json``)
is committed, so that the repository shows the last validated state; a unit
test fails when the committed report names a run kind's ``KIND_VERSION``
older than the code's (``tests/test_validation_report.py``).
"""
