"""Mutation testing of the kernels with cosmic-ray (``make mutants``; issue 15).

    python scripts/mutants.py run [--resume]   # init, filters, baseline, exec, report
    python scripts/mutants.py run --survivors  # test the survivors of the session again (new tests)
    python scripts/mutants.py report           # the summary of the session so far

The configuration is cosmic-ray.toml (modules, test command, operators); the session, its
report and the test output of every survivor go to .mutants/ (git-ignored). ``run`` starts a
new session unless --resume is given (then it carries on with the pending mutants) or
--survivors (then it forgets the survivors' results and tests them again).
Besides cosmic-ray's operator filter, functions named in
``[cosmic-ray.filters.definitions-filter] exclude`` ("path:function") are skipped.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "cosmic-ray.toml"
OUT = ROOT / ".mutants"
SESSION = OUT / "session.sqlite"
BIN = Path(sys.executable).parent


def sh(*args: str) -> None:
    print("+", " ".join(args), flush=True)
    subprocess.run(args, cwd=ROOT, check=True)


def skip_definitions(config: Path, session: Path) -> int:
    """Mark the mutations inside the excluded functions as skipped; returns how many."""
    from cosmic_ray.config import load_config
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    exclude = set(load_config(str(config)).sub("filters", "definitions-filter").get("exclude", ()))
    skipped = []
    with use_db(str(session), WorkDB.Mode.open) as db:
        for item in db.pending_work_items:
            if any(f"{m.module_path.as_posix()}:{m.definition_name}" in exclude for m in item.mutations):
                skipped.append(item.job_id)
        if skipped:
            db.set_multiple_results(
                skipped, WorkResult(output="Filtered definition", worker_outcome=WorkerOutcome.SKIPPED)
            )
    return len(skipped)


def _changed_line(diff: str) -> str:
    plus = [line[1:].strip() for line in diff.splitlines() if line.startswith("+") and not line.startswith("+++")]
    minus = [line[1:].strip() for line in diff.splitlines() if line.startswith("-") and not line.startswith("---")]
    return f"{' / '.join(minus)}  ->  {' / '.join(plus)}"


def report(session: Path) -> dict:
    """Counts of a session's outcomes, and one line per survivor; written to .mutants/report.txt."""
    dump = subprocess.run(
        [str(BIN / "cosmic-ray"), "dump", str(session)], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout
    counts: Counter[str] = Counter()
    survivors = []
    for line in dump.splitlines():
        item, result = json.loads(line)
        if result is None:
            counts["pending"] += 1
            continue
        outcome = result["worker_outcome"]
        if outcome == "skipped":
            counts["skipped"] += 1
        elif result["test_outcome"] == "survived":
            counts["survived"] += 1
            m = item["mutations"][0]
            where = f"{m['module_path']}:{m['start_pos'][0]}"
            survivors.append((where, m["definition_name"], m["operator_name"], _changed_line(result["diff"] or "")))
        elif result["test_outcome"] == "killed":
            counts["timeout" if result["output"] == "timeout" else "killed"] += 1
        else:
            counts[f"{outcome}/{result['test_outcome']}"] += 1
    tested = sum(v for k, v in counts.items() if k not in ("skipped", "pending"))
    lines = [
        f"mutants tested: {tested} (skipped by the filters: {counts['skipped']}, pending: {counts['pending']})",
        f"killed: {counts['killed']}, timeouts: {counts['timeout']}, survived: {counts['survived']}"
        + "".join(f", {k}: {v}" for k, v in sorted(counts.items()) if "/" in k),
        "",
    ]
    lines += [f"{where} {definition} {op}: {change}" for where, definition, op, change in sorted(survivors)]
    text = "\n".join(lines) + "\n"
    OUT.mkdir(exist_ok=True)
    (OUT / "report.txt").write_text(text, encoding="utf-8")
    print(text, end="")
    return dict(counts)


def forget_survivors(session: Path) -> int:
    """Drop the results of the surviving mutants, so that ``exec`` tests them again."""
    with sqlite3.connect(session) as db:
        return db.execute("DELETE FROM work_results WHERE test_outcome = 'SURVIVED'").rowcount


def run(resume: bool, survivors: bool) -> None:
    OUT.mkdir(exist_ok=True)
    cr = str(BIN / "cosmic-ray")
    cfg = str(CONFIG.relative_to(ROOT))
    session = str(SESSION.relative_to(ROOT))
    if survivors and SESSION.exists():
        print(f"survivors to test again: {forget_survivors(SESSION)}", flush=True)
    elif not (resume and SESSION.exists()):
        SESSION.unlink(missing_ok=True)
        sh(cr, "init", cfg, session)
        sh(str(BIN / "cr-filter-operators"), session, cfg)
        print(f"skipped by the definitions filter: {skip_definitions(CONFIG, SESSION)}", flush=True)
        sh(cr, "--verbosity", "WARNING", "baseline", cfg)
    t0 = time.monotonic()
    sh(cr, "exec", cfg, session)
    wall = time.monotonic() - t0
    report(SESSION)
    load = Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else []
    print(f"exec wall time: {wall / 60:.1f} min; load average at the end: {' '.join(load)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="a whole run: init, filters, baseline, exec, report")
    p_run.add_argument("--resume", action="store_true", help="carry on with the pending mutants of the session")
    p_run.add_argument("--survivors", action="store_true", help="test the survivors of the session again")
    sub.add_parser("report", help="summarise the session")
    args = parser.parse_args()
    if args.command == "run":
        run(args.resume, args.survivors)
    else:
        report(SESSION)


if __name__ == "__main__":
    main()
