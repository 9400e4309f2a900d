"""Test-suite options.

Tests marked ``full`` run a case at its default settings (the figures the
docs quote); they take minutes each and run only when the environment sets
``SKFGROW_FULL=1``.  The default suite runs the same cases on reduced
settings (``slow``).
"""
import os

import pytest


def pytest_collection_modifyitems(config, items):
    if os.environ.get("SKFGROW_FULL") == "1":
        return
    skip = pytest.mark.skip(reason="default-settings case run; set SKFGROW_FULL=1 to run it")
    for item in items:
        if "full" in item.keywords:
            item.add_marker(skip)
