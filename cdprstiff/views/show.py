"""``cdprstiff show``: a robot as text (``probe.format_robot``), and drawn (``plot.plot_robot``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import CdprError
from .probe import describe_robot, format_robot

if TYPE_CHECKING:
    from ..robot.model import Robot


def show_robot(robot: Robot, plot=None, *, pose=None, phi=None, orientation=None, dpi: float = 150) -> str:
    """What ``cdprstiff show`` prints (``format_robot``), the robot also drawn into the image
    file ``plot`` (see ``api.show``): ``pose``, ``phi`` and ``orientation`` are numbers, or
    text as the command line takes them (``"0.1,-0.2"``, ``"deg(10)"``)."""
    if plot is None and (pose, phi, orientation) != (None, None, None):
        raise CdprError("--pose, --phi and --orientation place the robot in its drawing: give --plot FILE too")
    if plot is not None:
        from ..robot.expr import ExpressionError, evaluate
        from .plot import parse_pose, plot_robot, robot_pose_at

        if phi is not None and orientation is not None:
            raise CdprError("give --phi (planar rigid body) or --orientation (spatial), not both")

        def angle(value):
            return evaluate(value) if isinstance(value, str) else value

        try:
            phi = None if phi is None else angle(phi)
            orientation = None if orientation is None else tuple(angle(v) for v in orientation)
        except ExpressionError as exc:
            raise CdprError(f"{'--phi' if phi is not None else '--orientation'}: {exc}") from None
        pose = parse_pose(pose) if isinstance(pose, str) else pose
        plot_robot(robot, plot, robot_pose_at(robot, pose, phi=phi, orientation=orientation), dpi=dpi)
    return format_robot(describe_robot(robot))
