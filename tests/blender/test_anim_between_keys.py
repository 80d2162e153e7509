# SPDX-License-Identifier: GPL-3.0-or-later
"""Between keys the imported motion is the engines': D3DX and Irrlicht interpolate
scale and position linearly and rotation by slerp; Blender interpolates each channel on its
own, quaternions component-wise. The importer adds keys where the two would differ, so that
every corpus file's skinned vertices and frame objects agree with the numpy reference of
test_skin_correctness within 1e-3 of the model's size at 0.21, 0.5 and 0.79 of the way
between keys (nlerp strays most near 0.21 and 0.79; at 0.5 it is exact)."""

from __future__ import annotations

import importlib

import bpy
import numpy as np
import pytest
from test_skin_correctness import (
    CORPUS,
    FILES,
    _eval_world_vertices,
    conversion_matrix,
    model_size,
    ref_skin,
    ref_worlds,
)

import xfile_core

TOL = 1e-3
FRACTIONS = (0.2113, 0.5, 0.7887)


def _moving(rel) -> bool:
    """Whether the file's first set has two keys somewhere (else nothing lies between keys)."""
    model = xfile_core.read_file(CORPUS / rel)
    return any(len(k.times) > 1 for s in model.animation_sets[:1] for a in s.animations for k in a.keys)


MOVING = [rel for rel in FILES if _moving(rel)]


def _between_ticks(aset, n: int = 4) -> list[float]:
    ticks = sorted({int(t) for a in aset.animations for k in a.keys for t in np.asarray(k.times).ravel()})
    picks = sorted(set(np.linspace(0, len(ticks) - 2, n).round().astype(int).tolist()))
    return [ticks[i] + f * (ticks[i + 1] - ticks[i]) for i in picks for f in FRACTIONS]


@pytest.mark.parametrize("rel", MOVING)
def test_motion_between_keys_is_the_engines(addon, clean_scene, corpus_dir, rel):
    importer = importlib.import_module(addon.__name__ + ".importer")
    path = corpus_dir / rel
    model = xfile_core.read_file(path)
    importer.import_file(bpy.context, str(path), importer.ImportOptions())
    act = bpy.data.actions[0]
    ticks_per_frame = act["x_ticks_per_frame"]
    conv = conversion_matrix()
    c4 = np.eye(4)
    c4[:3, :3] = conv
    size = model_size(model)
    anims = {a.target: a for a in model.animation_sets[0].animations}
    skinned = [m for m in model.all_meshes() if m.skin_weights]
    deformed = {ob.name for ob in bpy.data.objects if any(md.type == "ARMATURE" for md in ob.modifiers)}
    objects = {ob.name: ob for ob in bpy.data.objects if ob.type != "ARMATURE" and ob.name not in deformed}
    worst = 0.0
    for tick in _between_ticks(model.animation_sets[0]):
        frame = tick / ticks_per_frame
        bpy.context.scene.frame_set(int(np.floor(frame)), subframe=float(frame - np.floor(frame)))
        worlds = ref_worlds(model, anims, tick)
        for mesh in skinned:
            ob = next((o for o in bpy.data.objects if o.name in deformed
                       and len(o.data.vertices) == len(mesh.positions)
                       and {g.name for g in o.vertex_groups} == {sw.bone for sw in mesh.skin_weights}), None)
            if ob is None:
                continue
            ref, ok = ref_skin(mesh, worlds)
            err = float(np.abs(_eval_world_vertices(ob)[ok] - (ref @ conv.T)[ok]).max(initial=0.0))
            worst = max(worst, err / size)
        for name, w in worlds.items():
            ob = objects.get(name)
            if ob is None or name not in anims:
                continue
            want = c4 @ w.T @ np.linalg.inv(c4)
            got = np.array(ob.matrix_world)
            # A point of the model moved by the frame: translation plus the rotation's lever.
            err = float(np.abs(got[:3, 3] - want[:3, 3]).max()
                        + np.abs(got[:3, :3] - want[:3, :3]).max() * size)
            worst = max(worst, err / size)
    assert worst < TOL, f"{rel}: off by {worst:.2e} of the model's size between keys"
