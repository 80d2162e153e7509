# SPDX-License-Identifier: GPL-3.0-or-later
"""Written files replace the old ones only when complete: long names, failing writes, read-back checks."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from xfile_core import FaceList, Mesh, Scene, XFileError, read_file, write_file
from xfile_core.atomic import TEMP_PREFIX, write_atomically

REPO_ROOT = Path(__file__).resolve().parents[2]


def grid_scene(n: int = 40) -> Scene:
    """A mesh of n x n quads: a few hundred kilobytes of text."""
    xs, ys = np.meshgrid(np.arange(n + 1, dtype=np.float64), np.arange(n + 1, dtype=np.float64))
    pos = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    i = np.arange(n)[None, :] + (n + 1) * np.arange(n)[:, None]
    quads = np.stack([i, i + 1, i + n + 2, i + n + 1], axis=-1).reshape(-1, 4)
    faces = FaceList(np.full(len(quads), 4, dtype=np.int64), quads.ravel())
    return Scene(meshes=[Mesh(name="Grid", positions=pos, faces=faces)])


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(TEMP_PREFIX))


@pytest.mark.parametrize("length", [242, 255])
def test_a_name_of_up_to_255_bytes_is_written(tmp_path, length):
    name = "m" * (length - 2) + ".x"
    assert len(os.fsencode(name)) == length
    path = tmp_path / name
    write_file(path, grid_scene(4), format="bin")
    assert path.read_bytes()[:16] == b"xof 0303bin 0032"
    assert len(read_file(str(path)).all_meshes()[0].positions) == 25
    assert leftovers(tmp_path) == []


def test_a_write_that_hits_the_file_size_limit_keeps_the_old_file(tmp_path):
    """RLIMIT_FSIZE makes the write fail half way (EFBIG), as a full disk would."""
    path = tmp_path / "grid.x"
    write_file(path, grid_scene(4))
    before = path.read_bytes()
    script = textwrap.dedent(f"""
        import resource, signal, sys
        sys.path.insert(0, {str(REPO_ROOT)!r})
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_atomic_writes import grid_scene
        from xfile_core import XFileError, write_file
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (20000, resource.RLIM_INFINITY))
        try:
            write_file({str(path)!r}, grid_scene(40))
        except XFileError as e:
            print(e)
            sys.exit(3)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert proc.stdout.strip() == f"{path}: cannot write the file: File too large"
    assert path.read_bytes() == before
    assert leftovers(tmp_path) == []


def test_a_failed_read_back_keeps_the_old_file(tmp_path):
    path = tmp_path / "grid.x"
    write_file(path, grid_scene(4))
    before = path.read_bytes()

    def reject(tmp: str) -> None:
        assert Path(tmp).read_bytes() == b"new bytes"
        raise XFileError("not what was meant", source=tmp)

    with pytest.raises(XFileError) as info:
        write_atomically(path, [b"new ", b"bytes"], verify=reject)
    assert str(info.value) == f"{path}: the written file reads back wrong: not what was meant"
    assert path.read_bytes() == before
    assert leftovers(tmp_path) == []


def test_the_old_files_permissions_are_kept(tmp_path):
    path = tmp_path / "grid.x"
    path.write_bytes(b"old")
    path.chmod(0o640)
    write_file(path, grid_scene(2))
    assert path.stat().st_mode & 0o777 == 0o640
    assert path.read_bytes()[:4] == b"xof "
