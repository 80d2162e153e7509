# SPDX-License-Identifier: GPL-3.0-or-later
"""``x_convert``: arguments, then the plan, then the conversions (here or in worker
processes), then the report. Registered as a Blender command line command (``blender -c
x_convert ...``) by the package, and run from a checkout by ``scripts/x_convert.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from . import interrupt
from .arguments import build_parser, usage_error
from .plan import _RESERVED, Record, Task, plan, prepare_outputs, reserved_paths
from .report import Progress, print_record, write_report
from .tasks import run_task


def main(argv: list[str]) -> int:
    """Convert the inputs named in ``argv``; 0 when none failed, 1 when any failed, 2 on usage errors."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse exits on --help and on usage errors; a command must return
        return int(e.code or 0)
    if args.worker:
        from . import workers as cli_workers

        return cli_workers.worker_main(args.verbose)
    usage = usage_error(args)
    if not usage and args.asset_library:
        from .library.finish import register_refusal

        usage = register_refusal(args)
    if usage:
        print(f"x_convert: {usage}", file=sys.stderr)
        return 2
    problem = prepare_outputs(args)
    if problem:
        print(f"x_convert: {problem}", file=sys.stderr)
        return 2
    # Files changed since (this run's, or someone else's meanwhile) are never replaced by files
    # written beside an output; the margin covers the file system's coarser clock.
    since = time.time_ns() - 50_000_000
    if args.asset_library:
        from .library.plan import plan_library

        items = plan_library(args)
    else:
        items = plan(args)
    tasks = [t for t in items if isinstance(t, Task)]
    with tempfile.TemporaryDirectory(prefix="x_convert-") as scratch:
        reserved = os.path.join(scratch, "reserved.json")
        with open(reserved, "w", encoding="utf-8") as fh:
            json.dump(reserved_paths(items, args), fh)
        for t in tasks:
            t.reserved_file, t.since_ns = reserved, since
        try:
            with interrupt.Handling():
                return _run(args, items, tasks)
        finally:
            _RESERVED.pop(reserved, None)


def _run(args: argparse.Namespace, items: list[Task | Record], tasks: list[Task]) -> int:
    """Convert the planned tasks, print a line each and the summary; the exit code. A Ctrl-C
    stops the batch: the files done are reported (and in --report, marked interrupted), the one
    being converted leaves nothing, and the exit code is 130; the same command resumes."""
    total = len(items)
    progress = Progress(total)
    records: list[Record] = []

    def done(rec: Record) -> None:
        with interrupt.deferred():  # a file counted is a file printed
            records.append(rec)
            progress.clear()
            print_record(rec, args.verbose)
            progress.step(rec)

    pool = None
    try:
        if tasks and ((args.jobs > 1 and len(tasks) > 1) or args.timeout or args.blender):
            from . import workers as cli_workers

            for rec in items:
                if isinstance(rec, Record):
                    done(rec)
            pool = cli_workers.run_pool(tasks, args.jobs, args.verbose, args.timeout, args.blender)
            for rec in pool:
                done(rec)
        else:
            for item in items:
                done(item if isinstance(item, Record) else run_task(item, args.verbose))
    except KeyboardInterrupt as stop:
        for rec in _stopped_pool(pool, stop):  # what the workers finished meanwhile
            done(rec)
        progress.close()
        print(f"interrupted after {len(records)} of {total}", file=sys.stderr, flush=True)
        _report(args, items, records, interrupted=True)
        return interrupt.EXIT_CODE
    progress.close()
    failed = sum(r.status == "failed" for r in records)
    skipped = sum(r.status == "skipped" for r in records)
    converted = sum(r.status == "ok" for r in records)
    tail = ", ".join(f"{n} {what}" for n, what in ((skipped, "skipped"), (failed, "failed")) if n)
    print(f"{converted} of {total} converted" + (f" ({tail})" if tail else ""))
    errors, extra = [], None
    if args.asset_library:
        from .library.finish import finish, report_extra

        lines, errors = finish(args, records)
        for line in lines:
            print(line)
        for e in errors:
            print(f"x_convert: {e}", file=sys.stderr)
        extra = report_extra(args)
    _report(args, items, records, extra=extra)
    return 1 if failed or errors else 0


def _stopped_pool(pool, stop: KeyboardInterrupt) -> list[Record]:
    """Stop the worker pool after a Ctrl-C (when it came here rather than inside the pool, it is
    thrown into the pool so that the pool stops its workers); the records finished meanwhile."""
    if hasattr(stop, "records"):
        return stop.records
    if pool is None:
        return []
    try:
        pool.throw(KeyboardInterrupt)
    except KeyboardInterrupt as inside:
        return list(getattr(inside, "records", ()))
    except StopIteration:
        pass
    return []


def _report(args: argparse.Namespace, items: list[Task | Record], records: list[Record],
            interrupted: bool = False, extra: dict | None = None) -> None:
    if not args.report:
        return
    # In input order, whatever order the workers finished in.
    total = len(items)
    where = {id(item): i for i, item in enumerate(items)}
    where.update({t.src: i for i, t in enumerate(items) if isinstance(t, Task)})
    records.sort(key=lambda r: where.get(id(r), where.get(r.input, total)))
    write_report(Path(args.report), records, extra, interrupted)
