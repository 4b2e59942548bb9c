"""The on-disk cache of the analysis's compiled code: the kernels' own, keyed on every source of
the compiled code (cdprstiff/kernels/*.py and cdprstiff/analysis/*.py), not on one file.

``install_compile_cache()`` must run before the first ``njit(cache=True)`` of a module here
(``fast_measure`` calls it on import); it is the kernels' cache installer under a public name,
so that no module of the analysis reaches into the kernels' private modules itself.
"""

from __future__ import annotations

from ..kernels.cache import install as install_compile_cache

__all__ = ["install_compile_cache"]
