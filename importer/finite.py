# SPDX-License-Identifier: GPL-3.0-or-later
"""NaN and infinite matrices, replaced before any pass uses them. No bpy here.

A binary file can hold any float: a FrameTransformMatrix or a SkinWeights offset of NaN or
infinity would give NaN objects and bones, silently. The rest of the file is usually fine,
so the import goes on with a usable stand-in and one warning line names what was replaced:

- a frame's matrix becomes the identity (the frame sits at its parent's place);
- a bone's offset becomes the one that binds the mesh where the bone's frame rests
  (``Offset = MeshWorld · BoneWorld⁻¹``, as D3DX defines it), the identity when that frame is
  missing or not invertible.
"""

from __future__ import annotations

import numpy as np

from ..xfile_core.model import Frame, Scene

_SHOWN = 3  # replaced matrices named in the warning; the rest are counted


def _finite(m) -> bool:
    return m is None or bool(np.isfinite(np.asarray(m, dtype=np.float64)).all())


def _worlds(scene: Scene) -> tuple[dict[int, np.ndarray], dict[str, Frame]]:
    """File-space world matrices by frame id (World = Local · ParentWorld), and frames by name."""
    worlds: dict[int, np.ndarray] = {}
    by_name: dict[str, Frame] = {}
    for frame, parent in scene.all_frames():
        local = np.eye(4) if frame.matrix is None else np.asarray(frame.matrix, dtype=np.float64)
        worlds[id(frame)] = local @ (np.eye(4) if parent is None else worlds[id(parent)])
        if frame.name is not None:
            by_name.setdefault(frame.name, frame)
    return worlds, by_name


def _bind_offset(mesh_world: np.ndarray, bone: Frame | None, worlds: dict[int, np.ndarray]) -> np.ndarray:
    if bone is None:
        return np.eye(4)
    try:
        return mesh_world @ np.linalg.inv(worlds[id(bone)])
    except np.linalg.LinAlgError:
        return np.eye(4)


def replace_non_finite(scene: Scene) -> str | None:
    """Replace the scene's NaN and infinite frame matrices and bone offsets; the warning, or None."""
    replaced: list[str] = []
    for frame, _ in scene.all_frames():
        if not _finite(frame.matrix):
            frame.matrix = np.eye(4)
            replaced.append(f"frame '{frame.name}' (by the identity)")
    meshes = scene.all_meshes()
    if any(not _finite(sw.offset) for mesh in meshes for sw in mesh.skin_weights):
        worlds, by_name = _worlds(scene)  # after the frames' own repairs
        mesh_world = {id(m): worlds[id(f)] for f, _ in scene.all_frames() for m in f.meshes}
        for mesh in meshes:
            for sw in mesh.skin_weights:
                if not _finite(sw.offset):
                    world = mesh_world.get(id(mesh), np.eye(4))
                    sw.offset = _bind_offset(world, by_name.get(sw.bone), worlds)
                    replaced.append(f"the SkinWeights offset of bone '{sw.bone}' in mesh '{mesh.name}' "
                                    "(by the bone frame's rest pose)")
    if not replaced:
        return None
    more = f" and {len(replaced) - _SHOWN} more" if len(replaced) > _SHOWN else ""
    n = len(replaced)
    return (f"{n} matri{'x holds' if n == 1 else 'ces hold'} NaN or infinite numbers, replaced: "
            + ", ".join(replaced[:_SHOWN]) + more)
