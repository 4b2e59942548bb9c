"""The slow mark of tests in files another branch is still editing (test_kernels.py and
test_solvers.py here): kept out of those files until that branch is merged. Then each test
takes ``@pytest.mark.slow`` in its own file and this hook goes."""

from __future__ import annotations

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
SLOW = {  # file: its tests that take more than about 5 s (a parametrised test: every case)
    "test_kernels.py": {"test_random_robots_sweep", "test_random_robots_equal_reference"},
    "test_solvers.py": {"test_lp_wfw_is_inside_the_exact_wfw_and_covers_nearly_as_much"},
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.parent == HERE and item.originalname in SLOW.get(item.path.name, ()):
            item.add_marker(pytest.mark.slow)
