"""The real console script with faults made easy to hit, for tests that kill it from outside.

    python tests/fault_driver.py [--slow S] [--pause-at WHERE] -- ARGS...

runs ``cdprstiff ARGS...`` through ``cdprstiff.console.main`` (the same signal handling,
the same pool, the same files) after two test-only changes in this process, which forked
workers inherit:

- ``--slow S``: every chunk takes S seconds more (a sleep before the kernel), so that a
  test can stop a sweep half way however fast the kernel becomes;
- ``--pause-at WHERE``: print ``PAUSE WHERE`` on stderr and sleep 2 s at one moment of the
  final step, so that a test can send a signal exactly there: ``create`` (the new partial
  file laid out under its temporary name, not yet renamed), ``finish`` (all chunks
  computed, before anything of the final step), ``rename`` (the complete file closed, just
  before it is renamed), ``unlock`` (the result in place, the lock not yet released).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

PAUSE = 2.0  # s: the tests send their signal within milliseconds of the PAUSE line


def _pause(where: str) -> None:
    sys.stderr.write(f"PAUSE {where}\n")
    sys.stderr.flush()
    time.sleep(PAUSE)


def _slowed(real, seconds: float):
    def slow(*a, **k):
        time.sleep(seconds)
        return real(*a, **k)

    return slow


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--slow", type=float, default=0.0)
    ap.add_argument("--pause-at", choices=("create", "finish", "rename", "unlock"))
    ap.add_argument("args", nargs=argparse.REMAINDER)
    opts = ap.parse_args()
    args = opts.args[1:] if opts.args[:1] == ["--"] else opts.args

    from cdprstiff.run import files, store, sweep

    if opts.slow:
        from cdprstiff.kernels import fields

        # every class and model: the planar point mass's plain rows, the other classes' plain
        # rows, and the rows of a sweep with options (in blocks; the sleep is per block)
        for module, name in ((sweep, "evaluate_rows"), (sweep, "kernel_rows"), (fields, "evaluate_options_rows")):
            setattr(module, name, _slowed(getattr(module, name), opts.slow))
    if opts.pause_at == "finish":
        real_finish = store.SweepWriter.finish

        def finish(self, summary):
            _pause("finish")
            return real_finish(self, summary)

        store.SweepWriter.finish = finish
    elif opts.pause_at in ("rename", "create"):
        real_replace = os.replace
        suffix = files.PARTIAL_SUFFIX + (files.NEW_SUFFIX if opts.pause_at == "create" else "")

        def replace(src, dst, *a, **k):
            if str(src).endswith(suffix) and not str(src).endswith("png.partial"):
                _pause(opts.pause_at)
            return real_replace(src, dst, *a, **k)

        os.replace = replace  # the os module every writer uses
    elif opts.pause_at == "unlock":
        real_exit = files.OutputLock.__exit__

        def unlock(self, *exc):
            _pause("unlock")
            return real_exit(self, *exc)

        files.OutputLock.__exit__ = unlock

    from cdprstiff import console

    sys.argv = ["cdprstiff", *args]
    console.main()


if __name__ == "__main__":
    main()
