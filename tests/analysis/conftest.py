"""The slow mark of tests in files another branch is still editing (test_analysis_integrate.py
here): kept out of those files until that branch is merged. Then each test takes
``@pytest.mark.slow`` in its own file and this hook goes."""

from __future__ import annotations

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
SLOW = {  # file: its tests that take more than about 5 s, with the module fixture they share
    # the fixture `paper` integrates the six cases at two tolerances (about 20 s): every test
    # that takes it is slow, or the first one left in the quick tier pays for it
    "test_analysis_integrate.py": {
        "test_case3_area_is_the_triangle",
        "test_error_bars_contain_the_tighter_values",
        "test_agrees_with_richardson_extrapolation_of_the_grids",
        "test_the_max_column_is_converged",
    },
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.parent == HERE and item.originalname in SLOW.get(item.path.name, ()):
            item.add_marker(pytest.mark.slow)
