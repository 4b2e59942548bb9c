"""numba's on-disk cache keyed on every compiled source (``_cache``): ``install()`` before the
first ``njit(cache=True)`` of a module, for the compiled code outside the kernels too."""

from ._cache import install, package_digest

__all__ = ["install", "package_digest"]
