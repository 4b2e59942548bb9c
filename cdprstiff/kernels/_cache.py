"""numba's on-disk cache keyed on every source of the compiled code, not on one file.

numba keys a cached function on the hash of the file that defines it. A class kernel
(planar_rigid.py, ...) inlines functions and constants of _shared.py, _common.py and
closure.py, so an edit or an upgrade of those alone would load stale machine code. Every
locator numba tries is wrapped here so that, for a function of this package, the stamp also
holds the hash of every module under cdprstiff/kernels/ and cdprstiff/analysis/; functions
of other packages keep numba's own stamp. ``install()`` must run before the first
``njit(cache=True)`` of the package (it does: _common and fast_measure call it on import).
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from numba.core import caching

_PACKAGE = Path(__file__).resolve().parent.parent
_SOURCES = ("kernels", "analysis")


@functools.cache
def package_digest() -> str:
    """sha256 of the compiled code's sources (cdprstiff/kernels/*.py, cdprstiff/analysis/*.py)."""
    h = hashlib.sha256()
    for part in _SOURCES:
        for path in sorted((_PACKAGE / part).glob("*.py")):
            h.update(path.name.encode())
            h.update(path.read_bytes())
    return h.hexdigest()


class _PackageStamp:
    """Mixin: numba's stamp, plus package_digest() for the package's own files."""

    def get_source_stamp(self):
        stamp = super().get_source_stamp()
        py_file = getattr(self, "_py_file", None)
        if py_file is not None and Path(py_file).resolve().is_relative_to(_PACKAGE):
            return (stamp, package_digest())
        return stamp


def install() -> None:
    """Wrap numba's cache locators once (idempotent)."""
    classes = caching.CacheImpl._locator_classes
    if all(issubclass(cls, _PackageStamp) for cls in classes):
        return
    caching.CacheImpl._locator_classes = [
        cls if issubclass(cls, _PackageStamp) else type(f"Package{cls.__name__}", (_PackageStamp, cls), {})
        for cls in classes
    ]
