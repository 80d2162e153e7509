# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert --asset-library: models a minute, with previews and without.

    python bench/bench_asset_library.py [--count 300] [--jobs 1] [--out DIR] [--bank DIR] [--bank-every K]

A generated archive of ``--count`` small models in ten folders (``generate.write_model_set``:
grids of 200 to 4,000 triangles, a third of them skinned and animated) becomes a library
twice, each run a fresh ``scripts/x_convert.py`` process as a user runs it: with
``--no-previews`` (import, asset data, images, staged save, catalogs, contact sheet) and
with the 256-pixel Cycles previews (8 samples). Models a minute count the whole run (the
process start, the sheets at the end); the report's ``preview_seconds`` give the render
time per model. ``--bank DIR`` also runs over a real archive (the FPS Creator bank in
/work/wild, not in CI), every K-th of its files with ``--bank-every K`` (x_convert's ``--shard 1/K``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from generate import write_model_set

X_CONVERT = Path(__file__).resolve().parents[1] / "scripts" / "x_convert.py"


def run(inputs: list[str], library: Path, jobs: int, previews: bool) -> dict:
    """One x_convert run into ``library`` (fresh): wall seconds, the report's counts and preview times."""
    report = library.with_suffix(".json")
    cmd = [sys.executable, str(X_CONVERT), "--asset-library", str(library), "--jobs", str(jobs),
           "--report", str(report), *([] if previews else ["--no-previews"]), *inputs]
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    if not report.is_file():
        raise SystemExit(f"x_convert wrote no report (exit {proc.returncode}):\n{proc.stderr[-2000:]}")
    records = json.loads(report.read_text())["records"]
    ok = [r for r in records if r["status"] == "ok"]
    renders = [r["asset"]["preview_seconds"] for r in ok if r["asset"].get("preview_seconds")]
    return {"wall": wall, "ok": len(ok), "failed": sum(r["status"] == "failed" for r in records),
            "per_model": statistics.median(r["seconds"] for r in ok) if ok else 0.0,
            "render": statistics.median(renders) if renders else 0.0}


def line(label: str, r: dict) -> str:
    rate = r["ok"] / r["wall"] * 60 if r["wall"] else 0.0
    text = (f"{label:34} {r['ok']:5} ok {r['failed']:4} failed  {r['wall']:7.1f} s  {rate:6.0f} models/min  "
            f"median {r['per_model']:.2f} s a model")
    return text + (f", render {r['render']:.2f} s" if r["render"] else "")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=300, help="generated models (0: none)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, help="folder for the models and libraries (default: a temp dir)")
    ap.add_argument("--bank", type=Path, help="a real archive folder to run over as well")
    ap.add_argument("--bank-every", type=int, default=1, metavar="K", help="only every K-th file of --bank")
    args = ap.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="bench-assets-"))
    sets = []
    if args.count:  # --count 0: the bank alone
        models = write_model_set(out / "models", args.count)
        print(f"{len(models)} generated models in {out / 'models'}, --jobs {args.jobs}")
        sets.append(("generated", [str(out / "models")]))
    if args.bank:
        share = ["--shard", f"1/{args.bank_every}"] if args.bank_every > 1 else []
        sets.append((f"bank {args.bank.name}" + (f" (every {args.bank_every}th file)" if share else ""),
                     [*share, str(args.bank)]))
    for label, inputs in sets:
        for previews in (False, True):
            library = out / f"lib-{label.split()[0]}-{'previews' if previews else 'none'}"  # generated, bank
            if library.exists():
                raise SystemExit(f"{library} exists: give a fresh --out")
            print(line(f"{label}, {'previews' if previews else 'no previews'}",
                       run(inputs, library, args.jobs, previews)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
