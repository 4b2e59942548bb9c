"""Mutation testing with cosmic-ray (``make mutants``; issue 15), campaign by campaign.

    python scripts/mutants.py run [--resume]     # every campaign: init, filters, baseline, exec, report
    python scripts/mutants.py run --campaign schema --campaign report   # only these
    python scripts/mutants.py run --survivors    # test the survivors of the sessions again (new tests)
    python scripts/mutants.py report             # the summary of the sessions so far, by module
    python scripts/mutants.py list               # the campaigns, their modules and test commands

The configuration is cosmic-ray.toml: the [cosmic-ray] table is the campaign "kernel", each
[cosmic-ray.campaigns.NAME] table another one with its own module-path, test-command, timeout
and exclude; the operators filter is shared. ``{python}`` in a test command is this Python, and
the tests import cdprstiff from this tree (PYTHONPATH). Each campaign's config and session
(NAME.toml, NAME.sqlite) and the report of all of them (report.txt: counts and survivors by
module) go to .mutants/ (git-ignored). ``run`` starts new sessions unless --resume is given
(then it carries on with the pending mutants) or --survivors (then it forgets the survivors'
results and tests them again). Besides cosmic-ray's operator filter, functions named in
``[cosmic-ray.filters.definitions-filter] exclude`` or a campaign's ``exclude``
("path:function") are skipped.
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "cosmic-ray.toml"
OUT = ROOT / ".mutants"
BIN = Path(sys.executable).parent
BASE = "kernel"  # the campaign of the [cosmic-ray] table itself
CAMPAIGN_KEYS = ("module-path", "test-command", "timeout", "exclude")


def sh(*args: str) -> None:
    print("+", " ".join(args), flush=True)
    subprocess.run(args, cwd=ROOT, check=True)


def campaigns(config: Path = CONFIG) -> dict[str, dict]:
    """The campaigns of the configuration, in order: the base table's ("kernel") first, then
    [cosmic-ray.campaigns.*]; each a complete cosmic-ray config (the base table with the
    campaign's keys), ``{python}`` replaced, plus its ``exclude`` list of functions."""
    from cosmic_ray.config import ConfigDict, load_config

    base = load_config(str(config))
    extra = base.pop("campaigns", {})
    out = {}
    for name, own in [(BASE, {}), *extra.items()]:
        unknown = set(own) - set(CAMPAIGN_KEYS)
        if unknown:
            raise SystemExit(f"{config}: campaign {name}: unknown keys {sorted(unknown)}")
        cfg = ConfigDict({**base, **{k: v for k, v in own.items() if k != "exclude"}})
        cfg["test-command"] = cfg["test-command"].replace("{python}", sys.executable)
        excluded = list(base.sub("filters", "definitions-filter").get("exclude", ())) + list(own.get("exclude", ()))
        out[name] = {"config": cfg, "exclude": excluded}
    return out


def skip_definitions(exclude: list[str], session: Path) -> int:
    """Mark the mutations inside the excluded functions as skipped; returns how many."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    exclude = set(exclude)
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


def outcomes(session: Path) -> list[tuple[str, str, tuple | None]]:
    """(module, outcome, survivor) for every work item of a session: outcome is killed,
    timeout, survived, skipped, pending or worker/test outcome; survivor (where, function,
    operator, change) for a survivor."""
    dump = subprocess.run(
        [str(BIN / "cosmic-ray"), "dump", str(session)], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout
    out = []
    for line in dump.splitlines():
        item, result = json.loads(line)
        m = item["mutations"][0]
        module = m["module_path"]
        if result is None:
            out.append((module, "pending", None))
        elif result["worker_outcome"] == "skipped":
            out.append((module, "skipped", None))
        elif result["test_outcome"] == "survived":
            where = f"{module}:{m['start_pos'][0]}"
            change = _changed_line(result["diff"] or "")
            out.append((module, "survived", (where, m["definition_name"], m["operator_name"], change)))
        elif result["test_outcome"] == "killed":
            out.append((module, "timeout" if result["output"] == "timeout" else "killed", None))
        else:
            out.append((module, f"{result['worker_outcome']}/{result['test_outcome']}", None))
    return out


def _counts_line(counts: Counter) -> str:
    tested = sum(v for k, v in counts.items() if k not in ("skipped", "pending"))
    alive = f" ({100 * counts['survived'] / tested:.1f} % alive)" if tested else ""
    return (
        f"tested {tested}: killed {counts['killed']}, timeouts {counts['timeout']}, survived {counts['survived']}"
        + alive
        + "".join(f", {k}: {v}" for k, v in sorted(counts.items()) if "/" in k)
        + f"; skipped by the filters {counts['skipped']}, pending {counts['pending']}"
    )


def report(sessions: dict[str, Path]) -> dict[str, Counter]:
    """Counts by module over the sessions (campaign name -> session file) and every survivor,
    grouped by module; written to .mutants/report.txt. Returns the counts by module."""
    by_module: dict[str, Counter] = {}
    survivors: dict[str, list] = {}
    for name, session in sessions.items():
        if not session.exists():
            continue
        for module, outcome, survivor in outcomes(session):
            by_module.setdefault(module, Counter())[outcome] += 1
            if survivor:
                survivors.setdefault(module, []).append((name, *survivor))
    total: Counter = sum(by_module.values(), Counter())
    lines = [f"all modules: {_counts_line(total)}", ""]
    lines += [f"{module}: {_counts_line(counts)}" for module, counts in sorted(by_module.items())]
    for module in sorted(survivors):
        lines += ["", f"survivors in {module}:"]
        lines += [f"  [{c}] {where} {definition} {op}: {change}" for c, where, definition, op, change in
                  sorted(survivors[module], key=lambda s: (s[1].split(":")[0], int(s[1].split(":")[1])))]  # fmt: skip
    text = "\n".join(lines) + "\n"
    OUT.mkdir(exist_ok=True)
    (OUT / "report.txt").write_text(text, encoding="utf-8")
    print(text, end="")
    return by_module


def forget_survivors(session: Path) -> int:
    """Drop the results of the surviving mutants, so that ``exec`` tests them again."""
    with sqlite3.connect(session) as db:
        return db.execute("DELETE FROM work_results WHERE test_outcome = 'SURVIVED'").rowcount


def session_of(name: str) -> Path:
    return OUT / f"{name}.sqlite"


def run_campaign(name: str, campaign: dict, resume: bool, survivors: bool) -> float:
    """One campaign's session: new (init, the filters, the baseline) unless resumed; exec.
    Returns the exec wall time [s]."""
    cr = str(BIN / "cosmic-ray")
    session = session_of(name)
    cfg_path = OUT / f"{name}.toml"
    from cosmic_ray.config import serialize_config

    cfg_path.write_text(serialize_config(campaign["config"]), encoding="utf-8")
    cfg, db = str(cfg_path.relative_to(ROOT)), str(session.relative_to(ROOT))
    print(f"=== campaign {name}: {', '.join(_modules(campaign))}", flush=True)
    if survivors and session.exists():
        print(f"survivors to test again: {forget_survivors(session)}", flush=True)
    elif not (resume and session.exists()):
        session.unlink(missing_ok=True)
        sh(cr, "init", cfg, db)
        sh(str(BIN / "cr-filter-operators"), db, cfg)
        print(f"skipped by the definitions filter: {skip_definitions(campaign['exclude'], session)}", flush=True)
        sh(cr, "--verbosity", "WARNING", "baseline", cfg)
    t0 = time.monotonic()
    sh(cr, "exec", cfg, db)
    return time.monotonic() - t0


def _modules(campaign: dict) -> list[str]:
    paths = campaign["config"]["module-path"]
    return [paths] if isinstance(paths, str) else list(paths)


def run(names: list[str], resume: bool, survivors: bool) -> None:
    OUT.mkdir(exist_ok=True)
    # the tests import cdprstiff from this tree (a worktree may share another checkout's venv)
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    everything = campaigns()
    walls = {}
    for name in names or list(everything):
        walls[name] = run_campaign(name, everything[name], resume, survivors)
    report({name: session_of(name) for name in everything})
    load = Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else []
    times = ", ".join(f"{name} {wall / 60:.1f}" for name, wall in walls.items())
    print(f"exec wall time [min]: {times}; load average at the end: {' '.join(load)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="campaigns: init, filters, baseline, exec, and the report by module")
    p_run.add_argument("--campaign", action="append", default=[], metavar="NAME", help="only this one (repeatable)")
    p_run.add_argument("--resume", action="store_true", help="carry on with the pending mutants of the sessions")
    p_run.add_argument("--survivors", action="store_true", help="test the survivors of the sessions again")
    sub.add_parser("report", help="summarise the sessions, by module")
    sub.add_parser("list", help="the campaigns: modules, timeout, test command")
    args = parser.parse_args()
    everything = campaigns()
    if args.command == "run":
        unknown = [n for n in args.campaign if n not in everything]
        if unknown:
            parser.error(f"unknown campaign {unknown[0]!r}; choose from {', '.join(everything)}")
        run(args.campaign, args.resume, args.survivors)
    elif args.command == "list":
        for name, c in everything.items():
            print(f"{name}: {', '.join(_modules(c))} (timeout {c['config'].timeout:g} s)")
            print(f"  {c['config']['test-command']}")
    else:
        report({name: session_of(name) for name in everything})


if __name__ == "__main__":
    main()
