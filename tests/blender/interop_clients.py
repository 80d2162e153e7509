# SPDX-License-Identifier: GPL-3.0-or-later
"""The independent .x readers of ../shared/tools/clients (D3DX through Wine, Irrlicht, Panda3D)
and Assimp, run once per folder, and what our own reader says the files hold.

No tests live here. The clients are installed by ``bash ../shared/tools/clients/setup.sh``
(``.ci/run`` runs it) into ``<tempdir>/clients``; when they are missing a test fails in CI
(``CI`` set) and skips elsewhere, saying which ones and how to install them.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import needs
import numpy as np

import xfile_core
from xfile_core.tree import DataObject

REPO_ROOT = Path(__file__).resolve().parents[2]
TOOLS = REPO_ROOT.parent / "shared" / "tools" / "clients"
CLIENTS = Path(tempfile.gettempdir()) / "clients"
PANDA_PY = CLIENTS / "venv-panda" / "bin" / "python"
TIMEOUT = 120  # seconds per file for every client; our files load in well under a second

# The clients README's list of what Wine's d3dxof rejects where Microsoft's D3DX does not.
# Checked by wine_limits(); the skin and extension templates must be declared by the file.
WINE_DECLARED = {"xskinmeshheader", "skinweights", "vertexduplicationindices", "animtickspersecond",
                 "effectinstance", "effectparamfloats", "effectparamstring", "effectparamdword",
                 "decldata", "fvfdata"}
_EXPONENT = re.compile(rb"(?<![A-Za-z_0-9.-])-?[0-9]+\.?[0-9]*[eE][-+]?[0-9]+(?![A-Za-z_0-9.])")
# Irrlicht 1.8's CXMeshFileLoader reads a DeclData's first number without reading its '{'
# (FVFData and every other object call readHeadOfDataObject first): in text the number
# reader skips the brace, in binary it takes the brace token for a number and loses its
# place, so every binary DeclData (the second UV set) ends that mesh's parse with this warning.
IRR_BINARY_DECLDATA = ["No closing brace in DeclData.", "Line: 1"]


def missing_clients() -> list[str]:
    """The clients that are not installed, as 'name (what is missing)'."""
    out = []
    if not (TOOLS / "d3dx.py").is_file():
        out.append(f"client scripts ({TOOLS} is missing)")
    if not (CLIENTS / "d3dx_probe.exe").is_file() or shutil.which("wine") is None:
        out.append("D3DX (wine and d3dx_probe.exe)")
    if not (CLIENTS / "irr_probe").is_file():
        out.append("Irrlicht (irr_probe)")
    if not PANDA_PY.is_file():
        out.append("Panda3D (venv-panda)")
    if shutil.which("assimp") is None:
        out.append("Assimp (assimp-utils)")
    return out


def require_clients() -> None:
    """Fail in CI, skip elsewhere, when a client is not installed."""
    missing = missing_clients()
    if not missing:
        return
    needs.require(False, f"{', '.join(missing)}; run bash {TOOLS / 'setup.sh'}")


def _run_json(cmd: list[str], out: Path) -> dict:
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT * 20)
    if not out.is_file():
        raise AssertionError(f"{' '.join(cmd)} wrote no results (exit {proc.returncode}): "
                             f"{(proc.stderr or proc.stdout)[-2000:]}")
    return json.loads(out.read_text())


def _by_name(records: list[dict], key: str) -> dict[str, dict]:
    return {Path(r[key]).name: r for r in records}


def d3dx(folder: Path) -> dict[str, dict]:
    """File name -> the D3DX probe's record (stages dxfile, xfile, meshxof, mesh, hier)."""
    out = folder.parent / f"{folder.name}-d3dx.json"
    doc = _run_json([sys.executable, str(TOOLS / "d3dx.py"), str(folder), "-q", "--jobs", "2",
                     "--timeout", str(TIMEOUT), "-o", str(out)], out)
    return _by_name(doc["results"], "file")


def irrlicht(folder: Path) -> dict[str, dict]:
    """File name -> irr_probe's record (counts, ``clean``, ``loader_warnings``)."""
    out = folder.parent / f"{folder.name}-irr.json"
    doc = _run_json([sys.executable, str(TOOLS / "irr.py"), str(folder), "-q", "-j", "2",
                     "-t", str(TIMEOUT), "-o", str(out)], out)
    return _by_name(doc["files"], "path")


def panda(folder: Path) -> dict[str, dict]:
    """File name -> Panda3D's record (``clean``, ``triangles``, joints...)."""
    out = folder.parent / f"{folder.name}-panda.json"
    doc = _run_json([sys.executable, str(TOOLS / "panda.py"), str(folder), "-q", "-j", "2",
                     "-t", str(TIMEOUT), "--python", str(PANDA_PY), "-o", str(out)], out)
    return _by_name(doc["files"], "path")


def assimp(path: Path) -> dict[str, str]:
    """``assimp info`` as a dict of its 'Key: value' lines, plus 'returncode' and 'error'."""
    proc = subprocess.run(["assimp", "info", str(path)], capture_output=True, text=True, timeout=TIMEOUT)
    info = {"returncode": str(proc.returncode), "error": (proc.stderr or "")[-500:]}
    for line in proc.stdout.splitlines():
        key, sep, value = line.partition(":")
        if sep and key.strip() and key.strip() not in info:
            info[key.strip()] = value.strip()
    return info


def assimp_names(path: Path) -> dict[str, list[str]]:
    """The node, material and animation names ``assimp info`` lists for a file."""
    proc = subprocess.run(["assimp", "info", str(path)], capture_output=True, timeout=TIMEOUT)
    out: dict[str, list[str]] = {"nodes": [], "materials": [], "animations": []}
    section = None
    for line in proc.stdout.decode("utf-8", "replace").splitlines():
        if line.startswith("Named Materials:"):
            section = "materials"
        elif line.startswith("Named Animations:"):
            section = "animations"
        elif line.startswith("Node hierarchy:"):
            section = "nodes"
        elif section == "nodes" and line.strip():
            out["nodes"].append(re.sub(r" \(mesh [0-9, ]+\)$", "", line.lstrip("│├└╴ ")))
        elif section in ("materials", "animations") and re.match(r"^ {4,5}'", line):
            out[section].append(line.strip().split("'")[1])
        elif line and not line.startswith(" "):
            section = None
    return out


def wine_limits(path: Path) -> list[str]:
    """What in ``path`` Wine's d3dxof rejects where Microsoft's does not (the clients README)."""
    doc = xfile_core.read_tree(path)
    out = []
    if doc.header.format == "txt" and _EXPONENT.search(path.read_bytes()):
        out.append("numbers with an exponent")
    declared = {t.name.lower() for t in doc.templates}
    if any(m.type == "CSTRING" for t in doc.templates for m in t.members):
        out.append("CSTRING members")
    used, stack = set(), list(doc.objects)
    while stack:
        obj = stack.pop()
        if isinstance(obj, DataObject):
            used.add(obj.template.lower())
            stack.extend(obj.children)
    if (used & WINE_DECLARED) - declared:
        out.append(f"undeclared templates {sorted((used & WINE_DECLARED) - declared)}")
    for mesh in xfile_core.read_file(path).all_meshes():
        ml = mesh.material_list
        if ml is not None and len(ml.face_indexes) < len(mesh.faces):
            out.append(f"a MeshMaterialList of {len(ml.face_indexes)} indexes for {len(mesh.faces)} faces")
    return out


def irr_frames(path: Path, frames: list[int]) -> dict[int, np.ndarray]:
    """The vertex positions Irrlicht computes at each of ``frames`` (its frames are key ticks)."""
    proc = subprocess.run([str(CLIENTS / "irr_probe"), "--dump-frames", ",".join(map(str, frames)),
                           str(path)], capture_output=True, text=True, timeout=TIMEOUT)
    rec = next((json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")), None)
    if rec is None or "frames" not in rec:
        raise AssertionError(f"irr_probe --dump-frames gave no frames (exit {proc.returncode}): "
                             f"{(proc.stderr or proc.stdout)[-1000:]}")
    return {int(float(k)): np.asarray(v, dtype=np.float64).reshape(-1, 3) for k, v in rec["frames"].items()}


@dataclass
class FileCounts:
    """What a .x file holds, by our own reader: what every other reader must find too."""

    frames: int
    top_frames: int  # D3DX's hierarchy loader adds an unnamed root above several top frames
    meshes: int
    triangles: int  # n-gons as fans: what every reader here makes of them
    degenerate: int  # triangles with two coincident positions, which Panda's egg stage drops
    materials: list[int]  # per mesh, in file order
    buffers: int  # (mesh, material used) pairs: Irrlicht's and Assimp's mesh buffers
    bones: list[set[str]] = field(default_factory=list)  # per skinned mesh
    weighted_bones: int = 0  # SkinWeights with at least one weight, over all meshes
    decl_data: bool = False  # any mesh has a DeclData

    @property
    def d3dx_frames(self) -> int:
        """Frames D3DXLoadMeshHierarchyFromX builds: the file's, and a root above several."""
        return self.frames + (1 if self.top_frames > 1 else 0)


def file_counts(path: Path) -> FileCounts:
    scene = xfile_core.read_file(path)
    frames = sum(1 for _ in scene.all_frames())
    meshes = scene.all_meshes()
    triangles = degenerate = buffers = weighted = 0
    materials, bones = [], []
    for mesh in meshes:
        tris = fan_triangles(mesh)
        triangles += len(tris)
        p = np.asarray(mesh.positions)[tris]
        same = (np.all(p[:, 0] == p[:, 1], axis=1) | np.all(p[:, 1] == p[:, 2], axis=1)
                | np.all(p[:, 0] == p[:, 2], axis=1))
        degenerate += int(same.sum())
        ml = mesh.material_list
        materials.append(len(ml.materials) if ml else 0)
        used = ml.per_face(len(mesh.faces)) if ml and len(ml.materials) else np.zeros(1)
        buffers += len(np.unique(used))
        if mesh.skin_weights:
            bones.append({sw.bone for sw in mesh.skin_weights})
            weighted += sum(1 for sw in mesh.skin_weights if len(sw.indices))
    return FileCounts(frames, len(scene.frames), len(meshes), triangles, degenerate, materials, buffers,
                      bones, weighted, any(m.decl_data is not None for m in meshes))


def fan_triangles(mesh) -> np.ndarray:
    """(T, 3) vertex indexes of the mesh's faces split as fans from each face's first corner."""
    sizes = np.asarray(mesh.faces.sizes, dtype=np.int64)
    flat = np.asarray(mesh.faces.indices, dtype=np.int64)
    starts = mesh.faces.starts
    n_tris = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(len(sizes)), n_tris)
    k = np.arange(n_tris.sum()) - np.repeat(np.cumsum(n_tris) - n_tris, n_tris)
    base = starts[face]
    return np.column_stack([flat[base], flat[base + k + 1], flat[base + k + 2]])
