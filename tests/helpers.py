"""Helpers shared by the tests: the paper's robot files and small robot-file builders."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from cdprstiff.robot import Robot, load_robot, parse_robot

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
CASES = tuple(f"case{i}" for i in range(1, 7))

# A small valid robot file; tests replace one line of it to make one thing wrong.
MINIMAL_YAML = """\
name: tiny
points:
  B1: [0, 1]
  B2: [-1, -1]
  B3: [1, -1]
cables:
  - [B1, P]
  - [B2, P]
  - [B3, P]
grid: {n: 5}
"""


def case(name: str) -> Robot:
    """One of the paper's six robots, from configs/."""
    return load_robot(CONFIGS / f"{name}.yaml")


def robot_from(data: dict[str, Any], path: str = "<test>") -> Robot:
    """A robot from a plain dict, through YAML text and the real validator."""
    return parse_robot(yaml.safe_dump(data, sort_keys=False), path)
