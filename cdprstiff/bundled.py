"""The robot files shipped with cdprstiff (the paper's six cases), found by name."""

from __future__ import annotations

from pathlib import Path

from .errors import RobotFileError


def _config_dirs() -> list[Path]:
    here = Path(__file__).resolve().parent
    # installed wheel: cdprstiff/configs; source checkout or editable install: ../configs
    return [d for d in (here / "configs", here.parent / "configs") if d.is_dir()]


def bundled_names() -> list[str]:
    """Names of the bundled robots, sorted."""
    return sorted({p.stem for d in _config_dirs() for p in d.glob("*.yaml")})


def resolve(robot: str) -> Path:
    """A robot argument as a path: an existing file, else a bundled robot's name."""
    path = Path(robot)
    if path.exists() or path.suffix in (".yaml", ".yml") or "/" in robot:
        return path
    for d in _config_dirs():
        candidate = d / f"{robot}.yaml"
        if candidate.is_file():
            return candidate
    names = ", ".join(bundled_names()) or "none"
    raise RobotFileError(robot, None, f"no such file, and no bundled robot of that name (bundled: {names})")
