"""Test-suite options.

Tests marked ``@pytest.mark.slow`` (long physics checks: the steady chute,
the mu(I) sweep) are skipped by the default ``pytest`` so that it stays
within its budget of a few minutes on 2 cores; run them with
``pytest --runslow`` (or ``BASALSEIS_SLOW=1 pytest``).  CI runs them after
the default suite (``.ci/run``).

The suite runs in two pytest-xdist worker processes (``addopts`` in
``pyproject.toml``), a module's tests in one worker, so a module-scoped
fixture is built once.  Each worker compiles the kernels its tests call
(the disk cache is shared, but two workers that start on an empty cache both
compile the dry scene's kernels).  Tests must not share files outside
``tmp_path``.
"""
import os

import pytest


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False,
                     help="also run tests marked slow (long physics checks)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow") or os.environ.get("BASALSEIS_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow physics check: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
