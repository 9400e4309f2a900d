"""Test-suite options.

Tests marked ``full`` run a case at its default settings (the figures the
docs quote); they take minutes each and run only when the environment sets
``SKFGROW_FULL=1``.  The default suite runs the same cases on reduced
settings (``slow``).

The README's ``-n auto`` already runs one pytest-xdist worker per core, so
each worker keeps OpenBLAS (and OpenMP/MKL, if present) to one thread unless
the environment says otherwise.  With its own threads, each worker's BLAS
woke a second thread that spun on the other worker's core: on 2 cores
(2026-12-24, CHOLMOD venv) tests/test_cases.py took 151 s against 132 s
single-threaded, tests/test_collisions.py with test_embedding.py 168 s
against 128 s, and the system time fell from 75 s to 12 s and from 81 s to
15 s.  The libraries read these variables when they load, so this runs before
any test module imports numpy.
"""
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest  # noqa: E402


def pytest_collection_modifyitems(config, items):
    if os.environ.get("SKFGROW_FULL") == "1":
        return
    skip = pytest.mark.skip(reason="default-settings case run; set SKFGROW_FULL=1 to run it")
    for item in items:
        if "full" in item.keywords:
            item.add_marker(skip)
