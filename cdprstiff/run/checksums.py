"""The CRC-32s of a sweep file: of each field's bytes in each chunk and of its per-row
statistics (``checksums``, computed by the workers), of the summary and of the grid axes
(``summary_crc``, ``axes_crc``, written when the file is finished). No HDF5 here: the
workers compute their chunks' checksums with numpy and zlib alone."""

from __future__ import annotations

import zlib

import numpy as np


def checksum(array: np.ndarray) -> int:
    """CRC-32 of an array's bytes (C order)."""
    return zlib.crc32(memoryview(np.ascontiguousarray(array)).cast("B"))


def chained_checksum(arrays: list[np.ndarray]) -> int:
    """One CRC-32 of several arrays' bytes, one after the other (C order)."""
    crc = 0
    for a in arrays:
        crc = zlib.crc32(memoryview(np.ascontiguousarray(a)).cast("B"), crc)
    return crc


def checksums(fields: list[np.ndarray], rows: list[np.ndarray]) -> np.ndarray:
    """A chunk's checksums: one per field, then one of its per-row statistics together."""
    return np.array([*(checksum(a) for a in fields), chained_checksum(rows)], dtype=np.uint32)


def summary_crc(attrs) -> int:
    """CRC-32 of a summary's keys and stored values (in key order)."""
    crc = 0
    for key in sorted(attrs):
        crc = zlib.crc32(str(key).encode(), crc)
        crc = zlib.crc32(np.asarray(attrs[key]).tobytes(), crc)
    return crc


def axes_crc(axes: list[np.ndarray]) -> int:
    """CRC-32 of the grid axes' values, slowest first."""
    return chained_checksum(axes)
