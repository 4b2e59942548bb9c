"""Robot files: the safe expressions, the YAML schema and its validation, the frozen robot model,
and the robot files shipped with cdprstiff."""

from .schema import END_EFFECTOR, Cable, Grid, Robot, load_robot, parse_robot, read_input

__all__ = ["END_EFFECTOR", "Cable", "Grid", "Robot", "load_robot", "parse_robot", "read_input"]
