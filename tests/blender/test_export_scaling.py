# SPDX-License-Identifier: GPL-3.0-or-later
"""Export work grows with what the scene holds: deep hierarchies in linear time, long still
Bezier segments as their end keys."""

from __future__ import annotations

import time

import bpy
import numpy as np
import pytest
from test_export_animation import key_object
from test_export_common import cube_object, export, link, mod

pytestmark = pytest.mark.needs_exporter


def nested_empties(n: int) -> None:
    """A chain of ``n`` empties, each one unit along x from its parent."""
    bpy.ops.wm.read_homefile(use_empty=True)
    parent = None
    for i in range(n):
        ob = link(bpy.data.objects.new(f"E{i}", None))
        ob.location = (1.0, 0.0, 0.0)
        ob.parent = parent
        parent = ob


def export_seconds(addon, xdir, n: int) -> float:
    """Best of two exports of ``n`` nested empties (the machine is shared: the best is the steadiest)."""
    nested_empties(n)
    best = float("inf")
    for _ in range(2):
        start = time.perf_counter()
        result = export(addon, xdir / f"chain{n}.x")
        best = min(best, time.perf_counter() - start)
    assert result.frames == n
    return best


def test_nested_empties_export_in_linear_time(addon, xdir):
    small = export_seconds(addon, xdir, 1000)
    large = export_seconds(addon, xdir, 10000)
    # Linear is about 10x (measured 9x); walking every ancestor per object was about 100x.
    assert large < 30 * small, (small, large)
    frames = [f for f, _ in mod(addon, "xfile_core").read_file(str(xdir / "chain10000.x")).all_frames()]
    assert len(frames) == 10000
    np.testing.assert_allclose(frames[-1].matrix[3, :3], [1.0, 0.0, 0.0], atol=1e-6)


def test_a_still_bezier_segment_is_written_as_its_end_keys(addon, clean_scene, xdir):
    still = cube_object("Still")
    key_object(still, 0, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0))
    key_object(still, 1_000_000, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0))
    moving = cube_object("Moving")
    key_object(moving, 0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    key_object(moving, 10, (5.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    fcurves = mod(addon, "blender.compat").slot_fcurves(still.animation_data.action,
                                                getattr(still.animation_data, "action_slot", None))
    assert {k.interpolation for fc in fcurves for k in fc.keyframe_points} == {"BEZIER"}
    path = xdir / "still.x"
    export(addon, path, format="txt")
    # Every frame of a million would be 141 MB; the two end keys are a few hundred bytes.
    assert path.stat().st_size < 20_000
    model = mod(addon, "xfile_core").read_file(str(path))
    (aset,) = model.animation_sets
    anims = {a.target: a for a in aset.animations}
    tpf = 4800 / (bpy.context.scene.render.fps / bpy.context.scene.render.fps_base)
    for key in anims["Still"].keys:
        assert (key.times / tpf).tolist() == [0.0, 1_000_000.0]
    (pos,) = [k for k in anims["Still"].keys if k.key_type == 2]
    np.testing.assert_allclose(pos.values, [[1.0, 3.0, 2.0]] * 2, atol=1e-6)
    # A Bezier segment that moves is still sampled at every whole frame, eased as Blender plays it.
    (pos,) = [k for k in anims["Moving"].keys if k.key_type == 2]
    assert (pos.times / tpf).tolist() == [float(f) for f in range(11)]
    scene = bpy.context.scene
    scene.frame_set(3)
    np.testing.assert_allclose(pos.values[3, 0], moving.matrix_world.translation.x, atol=1e-5)
