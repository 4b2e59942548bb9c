"""Figures written to image files: the format of a file name, the default name of a result's
figure, and the writing itself (whole or not at all, reproducible byte for byte)."""

from __future__ import annotations

import os
from contextlib import suppress
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import CdprError

if TYPE_CHECKING:
    from matplotlib.figure import Figure


FORMATS = ("png", "pdf", "svg")
DPI = 150  # PNG pixels per inch; PDF and SVG sizes are in points (72 per inch)


def output_format(out: Path) -> str:
    """The image format named by ``out``'s suffix: png, pdf or svg."""
    fmt = Path(out).suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise CdprError(f"{out}: unknown image format {Path(out).suffix or '(no suffix)'!r}; use .png, .pdf or .svg")
    return fmt


def default_output(result: Path, field: str, cable: int | None = None, where: str | None = None) -> Path:
    """``results/case1.h5`` and ``lambda_min`` -> ``results/case1_lambda_min.png``; a cable
    and a slice add ``_cable2``, ``_z0.8``."""
    result = Path(result)
    parts = [result.stem, field]
    if cable is not None:
        parts.append(f"cable{cable}")
    if where:
        parts.append(where.replace("=", "").replace(" ", "").replace("/", "_").replace("*", ""))
    return result.with_name("_".join(parts) + ".png")


def save_figure(fig: Figure, out: Path, fmt: str, dpi: float = DPI) -> Path:
    """Write the figure (``fmt`` png, pdf or svg) into a temporary file that is moved into
    place only when whole."""
    out = Path(out)
    if out.is_dir():
        raise CdprError(f"{out}: is a directory; give a file name")
    tmp = out.with_name(out.name + ".partial")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=_metadata(fmt))
        os.replace(tmp, out)
    except OSError as exc:
        raise CdprError(f"{out}: cannot write: {exc.strerror or exc}") from None
    finally:
        with suppress(OSError):  # a directory in its way, a read-only directory: said above
            tmp.unlink(missing_ok=True)
    return out


def _metadata(fmt: str) -> dict:
    # no creation date: the same result gives the same file
    return {"png": {"Software": "cdprstiff"}, "pdf": {"CreationDate": None}, "svg": {"Date": None}}[fmt]
