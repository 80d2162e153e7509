# SPDX-License-Identifier: GPL-3.0-or-later
"""Run x_convert (``cli.main``) in this process with writes failing half way, as on a full disk.

    python limited_x_convert.py LIMIT ARGS... [:: ARGS...]

``LIMIT``: bytes a file may grow to (RLIMIT_FSIZE, with SIGXFSZ ignored: every write past
it fails with EFBIG, in Blender's exporters as in ours), or ``none``. Each ``::``-separated
command line runs in turn; prints ``rc N`` after each. Used by test_cli_outputs.py; not a test.
"""

from __future__ import annotations

import resource
import signal
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import dev_extension

dev_extension.isolate_user_resources()


def main(argv: list[str]) -> int:
    ext = dev_extension.enable()
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    try:
        if argv[0] != "none":
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (int(argv[0]), hard))
        runs, run = [], []
        for arg in argv[1:]:
            if arg == "::":
                runs.append(run)
                run = []
            else:
                run.append(arg)
        runs.append(run)
        for run in runs:
            rc = ext.module.cli.main(run)
            sys.stderr.flush()
            print(f"rc {rc}", flush=True)
        return 0
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        dev_extension.disable(ext)


if __name__ == "__main__":
    dev_extension.leave(main(sys.argv[1:]))
