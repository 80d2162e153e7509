# SPDX-License-Identifier: GPL-3.0-or-later
"""``x_convert --jobs N``: N worker processes, each its own Blender, convert one file at a time.

A worker is ``python scripts/x_convert.py --worker`` beside the bpy module (a checkout),
or ``blender -b -c x_convert --worker`` inside a Blender binary. It reads one JSON task a
line on stdin and answers each with one line ``RESULT_PREFIX + JSON record`` on its
stdout; whatever else is printed there (Blender's start-up lines) is ignored, and its
file descriptor 1 is pointed at nowhere while it converts. A worker that dies (a crash
in Blender, a kill) fails the file it held, with the exit code, the temporary files it was
writing are removed (the old output was never touched), and a new worker takes its place
for the files still to do.
"""

from __future__ import annotations

import contextlib
import json
import os
import queue
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from dataclasses import asdict
from pathlib import Path

import bpy

from .outputs import remove_leftovers
from .plan import Record, Task
from .tasks import run_task

READY = "@@x_convert ready"
RESULT_PREFIX = "@@x_convert result "
START_ATTEMPTS = 3
ISOLATED = "IO_SCENE_X_ISOLATED_RESOURCES"  # set by scripts/dev_extension.py with its temp folder


def worker_command(blender: str | None = None) -> tuple[list[str], bool]:
    """The command line that starts one worker, and whether it needs its own user resources.

    ``blender``: a Blender binary with the extension installed (``x_convert --blender``);
    by default the running Blender, or this Python beside the bpy module."""
    binary = blender or bpy.app.binary_path
    if blender or not getattr(bpy.app, "module", not binary):
        return [binary, "--background", "--command", "x_convert", "--worker"], False
    script = Path(__file__).resolve().parents[1] / "scripts" / "x_convert.py"
    if not script.is_file():
        raise RuntimeError(f"--jobs needs {script} (a checkout) or a Blender binary")
    return [sys.executable, str(script), "--worker"], True


def worker_main(verbose: bool = False) -> int:
    """The worker's loop: tasks from stdin, records to the original stdout. A Ctrl-C is the
    parent's to handle (it stops the workers it needs to): the worker ignores SIGINT."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.stdout.flush()
    channel = os.fdopen(os.dup(1), "w", buffering=1, encoding="utf-8")
    # Everything else printed to stdout from now on goes to stderr (verbose) or nowhere.
    sink = os.open(os.devnull, os.O_WRONLY) if not verbose else os.dup(2)
    os.dup2(sink, 1)
    os.close(sink)
    channel.write(READY + "\n")
    for line in sys.stdin:
        if not line.strip():
            continue
        task = Task(**json.loads(line))
        rec = run_task(task, verbose=True)  # fd 1 already leads nowhere
        channel.write(RESULT_PREFIX + json.dumps(asdict(rec)) + "\n")
    channel.close()
    return 0


class _Worker:
    """One worker process and the temporary user-resources folder it may have."""

    def __init__(self, verbose: bool, blender: str | None = None) -> None:
        cmd, own_resources = worker_command(blender)
        env = dict(os.environ)
        self.resources = None
        if own_resources:  # module-mode workers must not share (or write) one preferences folder
            self.resources = tempfile.mkdtemp(prefix="io_scene_x-worker-")
            env["BLENDER_USER_RESOURCES"] = self.resources
        elif env.get("BLENDER_USER_RESOURCES") and env.get("BLENDER_USER_RESOURCES") == env.get(ISOLATED):
            # A checkout isolated itself (scripts/dev_extension.py); a Blender binary needs the
            # user's own resources, where the extension is installed.
            del env["BLENDER_USER_RESOURCES"], env[ISOLATED]
        self.verbose = verbose
        # Its own session (process group on Windows): a terminal's Ctrl-C reaches the parent only,
        # which then stops the busy workers itself and removes what they were writing.
        apart = ({"creationflags": subprocess.CREATE_NEW_PROCESS_GROUP} if os.name == "nt"
                 else {"start_new_session": True})
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env,
                                     text=True, encoding="utf-8", errors="replace", bufsize=1, **apart)

    def read(self, prefix: str) -> str | None:
        """The rest of the next line starting with ``prefix``; None when the worker is gone."""
        for line in self.proc.stdout:
            if line.startswith(prefix):
                return line[len(prefix):].rstrip("\n")
            if self.verbose:
                sys.stderr.write(line)
        return None

    def send(self, task: Task) -> bool:
        try:
            self.proc.stdin.write(json.dumps(asdict(task)) + "\n")
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            return False
        return True

    def exit_reason(self) -> str:
        rc = self.proc.wait()
        self.cleanup()
        if rc < 0:
            with contextlib.suppress(ValueError):
                return f"killed by signal {signal.Signals(-rc).name}"
            return f"killed by signal {-rc}"
        return f"exit code {rc}"

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self.proc.stdin.close()
        try:
            self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.cleanup()

    def cleanup(self) -> None:
        if self.resources:
            shutil.rmtree(self.resources, ignore_errors=True)
            self.resources = None


def _start(verbose: bool, blender: str | None) -> tuple[_Worker | None, str]:
    """A worker that said it is ready, or None and why none would start."""
    why = ""
    for _ in range(START_ATTEMPTS):
        try:
            w = _Worker(verbose, blender)
        except (OSError, RuntimeError) as exc:  # a --blender that cannot run, no worker script
            return None, f"no worker process would start ({exc})"
        if w.read(READY) is not None:
            return w, ""
        why = w.exit_reason()
    return None, f"no worker process would start ({why})"


def _serve(tasks: queue.Queue, out: queue.Queue, verbose: bool, timeout: float | None = None,
           blender: str | None = None, state: dict | None = None) -> None:
    """Convert tasks in one worker until none are left. ``state`` (shared by the threads):
    ``started`` once any worker did; ``broken``, the reason no worker would start before
    any did (a Blender without the extension): the other files then fail with it at once,
    while a worker that will not start again after a crash is tried again for the next file."""
    state = _pool_state() if state is None else state
    worker: _Worker | None = None
    me = threading.get_ident()
    while not state["stop"].is_set():
        try:
            task = tasks.get_nowait()
        except queue.Empty:
            break
        if worker is None:
            if state["broken"]:
                out.put(Record(task.src, task.dst, "failed", state["broken"]))
                continue
            worker, why = _start(verbose, blender)
            if worker is None:
                if not state["started"]:
                    state["broken"] = why
                out.put(Record(task.src, task.dst, "failed", why))
                continue
            state["started"] = True
        # --timeout: a watchdog kills a worker that takes too long; it is then replaced like a crash.
        watchdog = threading.Timer(timeout, worker.proc.kill) if timeout else None
        if watchdog is not None:
            watchdog.start()
        with state["lock"]:
            state["busy"][me] = worker
        if state["stop"].is_set():  # stopped while it was being started
            worker.proc.kill()
        line = worker.read(RESULT_PREFIX) if worker.send(task) else None
        with state["lock"]:
            state["busy"].pop(me, None)
        timed_out = watchdog is not None and not watchdog.is_alive() and line is None
        if watchdog is not None:
            watchdog.cancel()
        if line is None:
            pid = worker.proc.pid
            reason = worker.exit_reason()
            # What it was writing is in the output's folder under temporary names with its pid.
            remove_leftovers(Path(task.dst).parent, pid)
            if state["stop"].is_set():
                worker = None  # stopped by a Ctrl-C: the file is neither done nor failed...
                if _written_in_this_run(task):  # ...unless its output was in place already
                    out.put(Record(task.src, task.dst, "ok", warnings=[
                        "finished as the batch was stopped; its other warnings were not received"]))
                break
            what = (f"took longer than {timeout:g} s and its worker was stopped" if timed_out
                    else f"the worker converting it died ({reason})")
            out.put(Record(task.src, task.dst, "failed", f"{what}; a new worker goes on with the rest"))
            worker = None
            continue
        data = json.loads(line)
        out.put(Record(**data))
    if worker is not None:
        worker.close()


def _written_in_this_run(task: Task) -> bool:
    """Whether the task's output is in place and this run wrote it (a worker stopped between
    renaming the file into place and reporting it): outputs are renamed whole, never partly."""
    try:
        return os.stat(task.dst).st_mtime_ns >= task.since_ns > 0
    except OSError:
        return False


def _pool_state() -> dict:
    """What the threads of one pool share: whether a worker ever started, why none would, the
    stop event (a Ctrl-C) and the busy workers by thread."""
    return {"started": False, "broken": "", "stop": threading.Event(), "busy": {}, "lock": threading.Lock()}


class PoolInterrupted(KeyboardInterrupt):
    """A Ctrl-C stopped the pool; ``records``: the files finished but not yet handed out."""

    def __init__(self, records: list[Record]) -> None:
        super().__init__()
        self.records = records


def run_pool(tasks: list[Task], jobs: int, verbose: bool = False, timeout: float | None = None,
             blender: str | None = None):
    """Yield one Record per task, in the order they finish, from ``jobs`` worker processes.

    ``timeout``: seconds one file may take before its worker is killed (the file fails);
    ``blender``: the Blender binary the workers run in (:func:`worker_command`). A Ctrl-C
    (KeyboardInterrupt in this thread) stops the pool: the busy workers are killed and their
    staged files removed, the idle ones closed, and :class:`PoolInterrupted` carries the
    records that finished meanwhile.
    """
    todo: queue.Queue = queue.Queue()
    for t in tasks:
        todo.put(t)
    out: queue.Queue = queue.Queue()
    state = _pool_state()
    args = (todo, out, verbose, timeout, blender, state)
    threads = [threading.Thread(target=_serve, args=args, daemon=True) for _ in range(min(jobs, len(tasks)))]
    for th in threads:
        th.start()
    try:
        for _ in tasks:
            yield out.get()
    except KeyboardInterrupt:
        state["stop"].set()
        with state["lock"]:
            busy = list(state["busy"].values())
        for worker in busy:
            with contextlib.suppress(OSError):
                worker.proc.kill()
        for th in threads:
            th.join(timeout=60)
        finished = []
        while True:
            try:
                finished.append(out.get_nowait())
            except queue.Empty:
                break
        raise PoolInterrupted(finished) from None
    for th in threads:
        th.join()
