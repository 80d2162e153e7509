# SPDX-License-Identifier: GPL-3.0-or-later
"""Large synthetic `.x` scenes for the benchmarks: a grid mesh, optionally skinned and animated.

Used by every script in bench/; needs only numpy and xfile_core (run from the repository root).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from xfile_core import (
    Animation,
    AnimationKey,
    AnimationSet,
    FaceList,
    Frame,
    Material,
    MaterialList,
    Mesh,
    MeshNormals,
    Scene,
    SkinHeader,
    SkinWeights,
    write_file,
)


def grid_dims(n_triangles: int) -> tuple[int, int]:
    """Quads along x and y so that 2 * nx * ny is close to ``n_triangles``."""
    quads = max(1, n_triangles // 2)
    nx = max(1, int(np.sqrt(quads * 2)))
    ny = max(1, quads // nx)
    return nx, ny


def grid_mesh(n_triangles: int, name: str = "Grid") -> Mesh:
    """A wavy grid in the file's XY plane with per-vertex normals and UVs, two materials."""
    nx, ny = grid_dims(n_triangles)
    xs, ys = np.meshgrid(np.linspace(0.0, 2.0, nx + 1), np.linspace(0.0, 1.0, ny + 1))
    zs = 0.05 * np.sin(xs * 7.0) * np.cos(ys * 5.0)
    positions = np.column_stack([xs.ravel(), ys.ravel(), zs.ravel()])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tris = np.column_stack([a, c, b, a, d, c]).reshape(-1, 3)  # clockwise seen from -z, as D3D front faces
    faces = FaceList.triangles(tris)
    dzdx = 0.35 * np.cos(xs * 7.0) * np.cos(ys * 5.0)
    dzdy = -0.25 * np.sin(xs * 7.0) * np.sin(ys * 5.0)
    normals = np.column_stack([dzdx.ravel(), dzdy.ravel(), -np.ones(dzdx.size)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    uvs = np.column_stack([xs.ravel() / 2.0, 1.0 - ys.ravel()])
    materials = [
        Material(name="Red", face_color=np.array([0.8, 0.1, 0.1, 1.0]), power=20.0),
        Material(name="Blue", face_color=np.array([0.1, 0.2, 0.8, 1.0]), power=5.0),
    ]
    per_face = (np.arange(len(tris)) // max(1, len(tris) // 8)) % 2
    return Mesh(
        name=name,
        positions=positions,
        faces=faces,
        normals=MeshNormals(normals, FaceList.triangles(tris)),
        uvs=uvs,
        material_list=MaterialList(2, per_face.astype(np.int64), materials),
    )


def skin(
    mesh: Mesh, root: Frame, bones: int = 64, keys: int = 500, weights_per_vertex: int = 4
) -> AnimationSet:
    """Bone chain along x under ``root``, up to 4 weights per vertex, and ``keys`` keys per bone."""
    xmin, xmax = mesh.positions[:, 0].min(), mesh.positions[:, 0].max()
    step = (xmax - xmin) / bones
    parent = root
    frames = []
    for i in range(bones):
        m = np.eye(4)
        m[3, 0] = xmin if i == 0 else step
        frame = Frame(name=f"Bone{i:02d}", matrix=m)
        parent.children.append(frame)
        frames.append(frame)
        parent = frame
    centers = xmin + step * (np.arange(bones) + 0.5)
    dist = np.abs(mesh.positions[:, 0:1] - centers[None, :])
    nearest = np.argsort(dist, axis=1)[:, :weights_per_vertex]
    w = 1.0 / (np.take_along_axis(dist, nearest, axis=1) + step)
    w /= w.sum(axis=1, keepdims=True)
    for b in range(bones):
        rows, cols = np.nonzero(nearest == b)
        offset = np.eye(4)
        offset[3, 0] = -(xmin + step * b)
        mesh.skin_weights.append(SkinWeights(f"Bone{b:02d}", rows.astype(np.int64), w[rows, cols], offset))
    mesh.skin_header = SkinHeader(weights_per_vertex, weights_per_vertex * 3, bones)
    times = np.arange(keys, dtype=np.int64) * 160
    anims = []
    for b, frame in enumerate(frames):
        angle = 0.3 * np.sin(times / 4800.0 * 2 * np.pi + b * 0.1)
        rot = np.column_stack([np.cos(angle / 2), np.zeros(keys), np.zeros(keys), np.sin(angle / 2)])
        pos = np.tile(frame.matrix[3, :3], (keys, 1))
        anims.append(
            Animation(
                name=f"Anim{b:02d}",
                target=frame.name,
                keys=[AnimationKey(0, times, rot), AnimationKey(2, times, pos)],
            )
        )
    return AnimationSet(name="Wave", animations=anims)


def grid_scene(n_triangles: int, *, skinned: bool = False, bones: int = 64, keys: int = 500) -> Scene:
    """The benchmark scene: one grid mesh in a frame; with ``skinned``, a bone chain and animation."""
    mesh = grid_mesh(n_triangles)
    scene = Scene()
    body = Frame(name="Body", matrix=np.eye(4), meshes=[mesh])
    scene.frames.append(body)
    if skinned:
        root = Frame(name="Skeleton", matrix=np.eye(4))
        scene.frames.append(root)
        scene.animation_sets.append(skin(mesh, root, bones, keys))
        scene.ticks_per_second = 4800
    return scene


def write_bench_files(
    outdir: str | os.PathLike,
    n_triangles: int,
    *,
    skinned: bool = False,
    formats: tuple[str, ...] = ("txt", "bin"),
) -> dict[str, Path]:
    """Write the scene once per encoding; returns {format: path}."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    scene = grid_scene(n_triangles, skinned=skinned)
    tag = f"{'skinned' if skinned else 'grid'}_{n_triangles}"
    paths = {}
    for fmt in formats:
        path = outdir / f"{tag}_{fmt}.x"
        if not path.exists():
            write_file(path, scene, fmt, 32)
        paths[fmt] = path
    return paths


def write_model_set(outdir: str | os.PathLike, count: int = 300, folders: int = 10) -> list[Path]:
    """``count`` small, different models in ``folders`` folders (an archive in miniature, for the
    asset library benchmark): grids of 200 to 4,000 triangles, every third one skinned (8 bones)
    and animated (48 keys), in text and binary by turns. Files already there are kept."""
    outdir = Path(outdir)
    paths = []
    for i in range(count):
        folder = outdir / f"group{i % folders:02d}"
        folder.mkdir(parents=True, exist_ok=True)
        skinned = i % 3 == 0
        path = folder / f"{'rig' if skinned else 'grid'}{i:04d}.x"
        if not path.exists():
            scene = grid_scene(200 + (i * 379) % 3800, skinned=skinned, bones=8, keys=48)
            write_file(path, scene, "bin" if i % 2 else "txt", 32)
        paths.append(path)
    return paths
