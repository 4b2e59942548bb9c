"""numba's on-disk cache keyed on every source of the compiled code, not on one file.

numba keys a cached function on the hash of the file that defines it. A class kernel
(planar_rigid.py, ...) inlines functions and constants of _common.py, closure.py and the
topic modules behind _shared.py, so an edit or an upgrade of those alone would load stale machine code. Every
locator numba tries is wrapped here so that, for a function of this package, the stamp also
holds the hash of every module under cdprstiff/kernels/ and cdprstiff/analysis/; functions
of other packages keep numba's own stamp. ``install()`` must run before the first
``njit(cache=True)`` of the package (it does: _common and fast_measure call it on import).

A cache directory that cannot be written (a read-only ``NUMBA_CACHE_DIR``, a package
installed read-only) is still read when it holds a function's cache: a complete cache made
once serves every later run; what is not in it is compiled and not saved, and stderr says
so once. A ``NUMBA_CACHE_DIR`` that can be neither written nor read from is passed over for
numba's next place (the package's ``__pycache__``, then the user's cache), with one note.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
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


_said: set[str] = set()  # the notes already written
_passed_over: set[str] = set()  # a NUMBA_CACHE_DIR that could not be written and held nothing


def _note(text: str) -> None:
    """``text`` on stderr, once a process (and not at all without a stderr)."""
    if text in _said:
        return
    _said.add(text)
    if sys.stderr is not None:
        try:
            sys.stderr.write(f"note: {text}\n")
            sys.stderr.flush()
        except (OSError, ValueError):
            pass


def _ours(py_file: str | None) -> bool:
    return py_file is not None and Path(py_file).resolve().is_relative_to(_PACKAGE)


class _PackageStamp:
    """Mixin: numba's stamp, plus package_digest() for the package's own files; a cache
    directory that cannot be written but holds the function's index is used read-only."""

    read_only = False

    def get_source_stamp(self):
        stamp = super().get_source_stamp()
        if _ours(getattr(self, "_py_file", None)):
            return (stamp, package_digest())
        return stamp

    @classmethod
    def from_function(cls, py_func, py_file):
        found = super().from_function(py_func, py_file)
        if found is not None or not _ours(py_file) or not os.path.exists(py_file):
            return found
        user = str(caching.config.CACHE_DIR or "")
        if not (
            issubclass(cls, caching.InTreeCacheLocator) or (user and issubclass(cls, caching.UserProvidedCacheLocator))
        ):
            return None  # the others: numba's own decision stands
        self = cls(py_func, py_file)
        path = Path(self.get_cache_path())
        module = Path(py_file).stem
        lineno = py_func.__code__.co_firstlineno
        if path.is_dir() and os.access(path, os.R_OK | os.X_OK) and any(path.glob(f"{module}.*-{lineno}.py*.nbi")):
            self.read_only = True
            return self
        if issubclass(cls, caching.UserProvidedCacheLocator):
            _passed_over.add(user)  # said when a kernel is saved elsewhere (_save_overload)
        return None


def _save_overload(save):
    @functools.wraps(save)
    def wrapper(self, sig, data):
        locator = self._impl.locator
        if getattr(locator, "read_only", False):
            _note(
                f"the kernel cache {locator.get_cache_path()} cannot be written and lacks some kernels: "
                "they are compiled again in every run"
            )
            return None
        if _passed_over and _ours(getattr(locator, "_py_file", None)):
            where = locator.get_cache_path()
            for user in sorted(_passed_over):
                _note(f"NUMBA_CACHE_DIR={user} cannot be written; the compiled kernels are cached in {where} instead")
        return save(self, sig, data)

    wrapper.cdprstiff_read_only = True
    return wrapper


def install() -> None:
    """Wrap numba's cache locators once (idempotent)."""
    if not getattr(caching.Cache.save_overload, "cdprstiff_read_only", False):
        caching.Cache.save_overload = _save_overload(caching.Cache.save_overload)
    classes = caching.CacheImpl._locator_classes
    if all(issubclass(cls, _PackageStamp) for cls in classes):
        return
    caching.CacheImpl._locator_classes = [
        cls if issubclass(cls, _PackageStamp) else type(f"Package{cls.__name__}", (_PackageStamp, cls), {})
        for cls in classes
    ]
