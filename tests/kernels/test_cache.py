"""numba's on-disk cache of the kernels follows every source they are compiled from.

numba keys a cached function on its own file only; a class kernel inlines _shared.py,
_common.py and closure.py, so without cdprstiff.kernels._cache an edit or upgrade of those
alone would run stale machine code.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT
from numba.core import caching

from cdprstiff.kernels import _cache, planar_rigid

PROBE = """
from numba import njit

from . import _common  # noqa: F401  (installs the package stamp)
from .closure import DECISION_RTOL


@njit(cache=True)
def decision_rtol():
    return DECISION_RTOL
"""

RUN = "from cdprstiff.kernels._probe import decision_rtol; print(repr(decision_rtol()))"


def _copy_package(dst: Path) -> Path:
    shutil.copytree(ROOT / "cdprstiff", dst / "cdprstiff", ignore=shutil.ignore_patterns("__pycache__"))
    (dst / "cdprstiff" / "kernels" / "_probe.py").write_text(PROBE)
    return dst / "cdprstiff"


def _run(pkg_parent: Path, cache: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(pkg_parent), "NUMBA_CACHE_DIR": str(cache)}
    proc = subprocess.run(
        [sys.executable, "-c", RUN], cwd=pkg_parent, env=env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


@pytest.mark.slow
def test_an_edit_of_an_imported_module_alone_recompiles_the_cached_function(tmp_path):
    """The probe's own file stays the same; only closure.py (whose constant it freezes)
    changes between the runs: the second run must see the new value, not the cached one."""
    pkg = _copy_package(tmp_path / "src")
    cache = tmp_path / "cache"
    assert _run(tmp_path / "src", cache) == "1e-12"
    assert _run(tmp_path / "src", cache) == "1e-12"  # loaded from the cache
    assert any(cache.rglob("*_probe*.nbi"))
    closure = pkg / "kernels" / "closure.py"
    text = closure.read_text()
    assert "DECISION_RTOL = 1e-12" in text
    closure.write_text(text.replace("DECISION_RTOL = 1e-12", "DECISION_RTOL = 3e-12"))
    assert _run(tmp_path / "src", cache) == "3e-12"


def test_every_locator_is_wrapped_and_a_kernel_stamp_holds_the_package_digest():
    _cache.install()
    _cache.install()  # idempotent: no double wrapping
    classes = caching.CacheImpl._locator_classes
    assert classes
    assert all(issubclass(c, _cache._PackageStamp) for c in classes)
    assert all(sum(b.__name__.startswith("Package") for b in c.__mro__) == 1 for c in classes)  # once
    stamp = caching.FunctionCache(planar_rigid._tile.py_func)._impl.locator.get_source_stamp()
    assert isinstance(stamp, tuple)
    assert stamp[1] == _cache.package_digest()


def test_functions_of_other_packages_keep_numbas_stamp(tmp_path):
    mod = tmp_path / "elsewhere.py"
    mod.write_text("def f(x):\n    return x + 1\n")
    sys.path.insert(0, str(tmp_path))
    try:
        import elsewhere

        stamp = caching.FunctionCache(elsewhere.f)._impl.locator.get_source_stamp()
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("elsewhere", None)
    assert not (isinstance(stamp, tuple) and len(stamp) == 2 and stamp[1] == _cache.package_digest())


def test_the_digest_covers_the_kernels_and_analysis_sources(tmp_path, monkeypatch):
    pkg = _copy_package(tmp_path)
    monkeypatch.setattr(_cache, "_PACKAGE", pkg)
    _cache.package_digest.cache_clear()
    try:
        before = _cache.package_digest()
        for rel in ("kernels/_shared.py", "analysis/fast_measure.py"):
            path = pkg / rel
            path.write_text(path.read_text() + "\n# edited\n")
            after = _cache.package_digest.__wrapped__()
            assert after != before, rel
            before = after
        (pkg / "cli.py").write_text((pkg / "cli.py").read_text() + "\n# edited\n")
        assert _cache.package_digest.__wrapped__() == before  # not a compiled source
    finally:
        _cache.package_digest.cache_clear()


RUN_STATS = (
    "import sys; from cdprstiff.kernels._probe import decision_rtol; decision_rtol(); "
    "print(len(decision_rtol.stats.cache_hits), len(decision_rtol.stats.cache_misses))"
)


def _read_only_run(pkg_parent: Path, cache: Path, mount: Path) -> subprocess.CompletedProcess:
    """The probe with NUMBA_CACHE_DIR=``mount``, ``cache`` mounted there read-only (in a
    mount namespace of its own: nothing outside it sees the mount)."""
    mount.mkdir(exist_ok=True)
    script = (
        f'mount --bind "{cache}" "{mount}" && mount -o remount,ro,bind "{mount}" && exec "{sys.executable}" -c "$RUN"'
    )
    env = {**os.environ, "PYTHONPATH": str(pkg_parent), "NUMBA_CACHE_DIR": str(mount), "RUN": RUN_STATS}
    return subprocess.run(
        ["unshare", "-m", "sh", "-c", script], cwd=pkg_parent, env=env, capture_output=True, text=True, timeout=300
    )


def _can_mount_read_only(tmp: Path) -> bool:
    if not shutil.which("unshare") or os.geteuid() != 0:
        return False
    (tmp / "a").mkdir()
    (tmp / "b").mkdir()
    probe = f'mount --bind "{tmp}/a" "{tmp}/b" && mount -o remount,ro,bind "{tmp}/b" && ! touch "{tmp}/b/x" 2>/dev/null'
    return subprocess.run(["unshare", "-m", "sh", "-c", probe], capture_output=True).returncode == 0


@pytest.mark.slow
def test_a_read_only_cache_directory_that_holds_the_kernels_is_used_without_compiling(tmp_path):
    if not _can_mount_read_only(tmp_path):
        pytest.skip("needs root and unshare to mount a directory read-only")
    pkg = _copy_package(tmp_path / "src")
    cache = tmp_path / "cache"
    assert _run(tmp_path / "src", cache) == "1e-12"  # compiled into the cache, which is then made read-only
    done = _read_only_run(tmp_path / "src", cache, tmp_path / "ro")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["1", "0"], done.stdout  # one cache hit, no miss: nothing compiled
    assert done.stderr == ""
    assert not list((pkg / "kernels").rglob("*.nbi"))  # nothing went to the package's __pycache__

    # an empty read-only cache directory: compiled, cached in the package's __pycache__, said once
    empty = tmp_path / "empty"
    empty.mkdir()
    done = _read_only_run(tmp_path / "src", empty, tmp_path / "ro2")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["0", "1"]
    assert done.stderr.count("note: NUMBA_CACHE_DIR=") == 1, done.stderr
    assert (
        f"cannot be written; the compiled kernels are cached in {pkg / 'kernels' / '__pycache__'} instead"
        in done.stderr
    )
    assert list((pkg / "kernels" / "__pycache__").glob("_probe.*.nbi"))
