"""Shared fixtures: the paper's robots and robot files written to tmp_path."""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

# The suite sends SIGINT to the real CLI as a user's Ctrl-C would. A runner started with SIGINT
# ignored (a background job of a shell without job control) would hand that on to every child
# (an ignored signal stays ignored across exec): give the children the default again.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

sys.path.insert(0, str(Path(__file__).resolve().parent))  # helpers.py and reference/

from helpers import CASES, case

from cdprstiff.robot import Robot


def pytest_configure(config):
    # With NUMBA_DISABLE_JIT=1 (the mutation campaigns) the kernels run as plain Python, where
    # numpy scalars warn on a division by zero that compiled code (error_model="numpy") does
    # silently; the values are the same, so the warnings are not errors there.
    if os.environ.get("NUMBA_DISABLE_JIT") == "1":
        config.addinivalue_line("filterwarnings", "ignore::RuntimeWarning")


@pytest.fixture(scope="session")
def case1() -> Robot:
    """The paper's Case 1 (configs/case1.yaml)."""
    return case("case1")


@pytest.fixture(scope="session")
def cases() -> dict[str, Robot]:
    """All six of the paper's cases, by name."""
    return {name: case(name) for name in CASES}


@pytest.fixture
def write_yaml(tmp_path: Path) -> Callable[..., Path]:
    """write_yaml(text, name="robot.yaml") writes a robot file into tmp_path and returns its path."""

    def write(text: str, name: str = "robot.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write


@pytest.fixture(scope="session")
def sweep_result(tmp_path_factory) -> Callable:
    """sweep_result(robot, **options) -> Swept(robot, path, summary): ``robot`` swept in-process
    (``run_sweep``, one worker) into a result file in a folder of its own, once a session: the
    same robot (grid included) with the same options gives the same file again. For tests that
    read results; a test that changes a result file or its folder sweeps its own."""
    from helpers import Swept

    from cdprstiff.run.sweep import run_sweep

    made: dict[str, Swept] = {}

    def sweep(robot: Robot, **options) -> Swept:
        key = repr((robot, robot.source, robot.path, sorted(options.items())))
        if key not in made:
            path = tmp_path_factory.mktemp("swept") / f"{robot.name}.h5"
            made[key] = Swept(robot, path, run_sweep(robot, path, workers=1, **options))
        swept = made[key]
        return swept._replace(summary=dict(swept.summary))  # a summary of its own to each test

    return sweep
