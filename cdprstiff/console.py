"""The console script ``cdprstiff``: signals are handled from the first moment, then the CLI.

The handlers of ``run.interrupt`` are installed before typer, rich and the rest of the CLI
are imported, so that a Ctrl-C or SIGTERM during start-up too ends with exit code 130 or
143 and one line, not a traceback.
"""

from __future__ import annotations

import sys


def main() -> None:
    from .run import interrupt

    interrupt.install()
    try:
        from .cli import run
    except KeyboardInterrupt as exc:
        sys.stderr.write("interrupted: nothing was written\n")
        sys.exit(getattr(exc, "exit_code", 130))
    run()
