# SPDX-License-Identifier: GPL-3.0-or-later
"""Run one planned task, in this process or a worker: a conversion, or an asset library's asset."""

from __future__ import annotations

from .convert import convert_task
from .plan import Record, Task


def run_task(task: Task, verbose: bool = False) -> Record:
    """The record of one task; never raises for a bad file."""
    if task.asset:
        from .library.asset import build_asset  # the library's modules load only when building one

        return build_asset(task, verbose)
    return convert_task(task, verbose)
