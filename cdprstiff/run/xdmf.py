"""The XDMF sidecar of a 3-D result (ParaView, VisIt): ``OUT.xdmf`` next to ``OUT.h5``."""

from __future__ import annotations

import os
from contextlib import suppress
from pathlib import Path

import h5py

from .sweep_reader import axis_names, open_file, plain, reading


def xdmf_path(out: Path) -> Path:
    """The XDMF sidecar of a 3-D result: ``OUT.xdmf`` next to ``OUT.h5``."""
    return Path(out).with_suffix(".xdmf")


_XDMF_TYPES = {"f": ("Float", 8), "u": ("UChar", 1), "i": ("Int", 4)}


def escape(text: str) -> str:
    """Text for XML content (no module import: this runs after the workers have forked)."""
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def quoteattr(text: str) -> str:
    return '"' + escape(text).replace('"', "&quot;") + '"'


def write_xdmf(path: Path) -> Path | None:
    """Write the XDMF 3 sidecar of a result with three grid axes (spatial, or an orientation
    sweep, whose phi is drawn as the third coordinate), so that ParaView (and VisIt) open the
    HDF5 file as a rectilinear grid with every scalar field as a point attribute. None for a
    planar grid. Written into a temporary file and moved into place; the HDF5 file is named
    relative to the sidecar, so the two can be moved together. Fields with a per-cable axis
    (``tension``) and lzf-compressed fields (an h5py filter other readers lack) are left out.
    """
    path = Path(path)
    with open_file(path) as f, reading(path):
        axes = axis_names(f)
        if len(axes) != 3:
            return None
        sizes = [int(f[a].size) for a in axes]
        fields = []
        for name, d in f.items():
            if not isinstance(d, h5py.Dataset) or name in axes or d.shape != tuple(sizes):
                continue
            if d.compression == "lzf" or d.dtype.kind not in _XDMF_TYPES:
                continue
            fields.append((name, *_XDMF_TYPES[d.dtype.kind][:1], d.dtype.itemsize))
        title = plain(f.attrs.get("name", path.stem))
    h5 = escape(path.name)
    dims = " ".join(map(str, sizes))
    lines = [
        '<?xml version="1.0" ?>',
        '<Xdmf Version="3.0">',
        "  <Domain>",
        f'    <Grid Name={quoteattr(str(title))} GridType="Uniform">',
        f'      <Topology TopologyType="3DRectMesh" Dimensions="{dims}"/>',
        '      <Geometry GeometryType="VXVYVZ">',
    ]
    for axis in reversed(axes):  # X, Y, Z: the fastest axis first
        n = sizes[axes.index(axis)]
        lines.append(
            f'        <DataItem Dimensions="{n}" NumberType="Float" Precision="8" Format="HDF">{h5}:/{axis}</DataItem>'
        )
    lines.append("      </Geometry>")
    for name, kind, size in fields:
        lines += [
            f'      <Attribute Name={quoteattr(name)} AttributeType="Scalar" Center="Node">',
            f'        <DataItem Dimensions="{dims}" NumberType="{kind}" Precision="{size}" Format="HDF">'
            f"{h5}:/{escape(name)}</DataItem>",
            "      </Attribute>",
        ]
    lines += ["    </Grid>", "  </Domain>", "</Xdmf>", ""]
    out = xdmf_path(path)
    tmp = out.with_name(out.name + ".partial")
    try:
        tmp.write_text("\n".join(lines), encoding="utf-8")
        os.replace(tmp, out)
    finally:
        with suppress(OSError):
            tmp.unlink()
    return out
