"""The input files shipped with cdprstiff (the paper's six cases, the paper's design family),
found by name."""

from __future__ import annotations

from pathlib import Path

from ..errors import RobotFileError


def _config_dirs() -> list[Path]:
    here = Path(__file__).resolve().parent.parent  # the package
    # installed wheel: cdprstiff/configs; source checkout or editable install: ../configs
    return [d for d in (here / "configs", here.parent / "configs") if d.is_dir()]


def _kind(path: Path) -> str:
    return "study" if path.stem.startswith("study_") else "robot"


def bundled_names(kind: str = "robot") -> list[str]:
    """Names of the bundled robots (or studies: files named study_*.yaml), sorted."""
    return sorted({p.stem for d in _config_dirs() for p in d.glob("*.yaml") if _kind(p) == kind})


def resolve(name: str, kind: str = "robot") -> Path:
    """An input argument as a path: an existing file, else the name of a bundled robot (or
    study)."""
    if not str(name).strip():  # Path("") is ".", the current directory
        why = f"no file name given (an empty name); give a {kind} file or a bundled name"
        raise RobotFileError(repr(name), None, why)
    path = Path(name)
    if path.exists() or path.is_symlink() or path.suffix in (".yaml", ".yml") or "/" in name:
        return path
    for d in _config_dirs():
        candidate = d / f"{name}.yaml"
        if candidate.is_file() and _kind(candidate) == kind:
            return candidate
    names = ", ".join(bundled_names(kind)) or "none"
    raise RobotFileError(name, None, f"no such file, and no bundled {kind} of that name (bundled: {names})")
