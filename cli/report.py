# SPDX-License-Identifier: GPL-3.0-or-later
"""What a run tells: a line per input, the progress line and the JSON report (no bpy)."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

from ..xfile_core.atomic import write_atomically
from .plan import Record

MAX_WARNINGS = 3  # per file on stderr, unless --verbose; --report keeps all of them


def print_record(rec: Record, verbose: bool = False) -> None:
    shown = rec.warnings if verbose or len(rec.warnings) <= MAX_WARNINGS else rec.warnings[:MAX_WARNINGS - 1]
    for w in shown:
        print(f"warning {rec.input}: {w}", file=sys.stderr)
    if verbose:
        for line in rec.infos:
            print(f"info {rec.input}: {line}", file=sys.stderr)
    if len(shown) < len(rec.warnings):
        print(f"warning {rec.input}: {len(rec.warnings) - len(shown)} more warnings "
              "(--report or --verbose lists them all)", file=sys.stderr)
    if rec.status == "ok":
        print(f"ok {rec.input} -> {rec.output}", flush=True)
    elif rec.status == "skipped":
        print(f"skipped {rec.input}: {rec.reason}", file=sys.stderr)
    else:
        print(f"FAILED {rec.input}: {rec.reason}", file=sys.stderr, flush=True)


def record_dict(rec: Record) -> dict:
    """A record as the report writes it (``asset`` only in an asset library's report)."""
    out = asdict(rec)
    if not out["asset"]:
        del out["asset"]
    return out


def write_report(path: Path, records: list[Record], extra: dict | None = None,
                 interrupted: bool = False) -> None:
    """The JSON report: one record per input, in input order where the inputs were given;
    ``extra``: more top-level entries (an asset library's); ``interrupted``: a Ctrl-C stopped
    the run (the records are the files done before it)."""
    data = {"version": 1, **(extra or {}), "records": [record_dict(r) for r in records]}
    if interrupted:
        data["interrupted"] = True
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, [(json.dumps(data, indent=1) + "\n").encode("utf-8")])


class Progress:
    """A progress line on stderr: rewritten in place on a terminal, every few seconds otherwise."""

    def __init__(self, total: int) -> None:
        self.total = total
        self.done = self.failed = 0
        self.start = self.last = time.monotonic()
        self.tty = sys.stderr.isatty()

    def step(self, rec: Record) -> None:
        self.done += 1
        self.failed += rec.status == "failed"
        now = time.monotonic()
        if self.tty or now - self.last >= 5.0:
            self.last = now
            self._show(end="\r" if self.tty else "\n")

    def _show(self, end: str) -> None:
        elapsed = time.monotonic() - self.start
        sys.stderr.write(f"progress: {self.done}/{self.total} ({self.failed} failed, {elapsed:.1f} s){end}")
        sys.stderr.flush()

    def clear(self) -> None:
        """On a terminal, wipe the progress line before another line is printed over it."""
        if self.tty and self.done:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()

    def close(self) -> None:
        if self.total:
            self._show(end="\n")
