# SPDX-License-Identifier: GPL-3.0-or-later
"""What an artist animates plays the same after export and import: world points of the
evaluated meshes at whole frames and between them, within 1e-5 of the model's size.

Scenes built with bpy: keys off the frame grid, constant steps, sets that key only some
channels, objects moved by bones or empties that are not written, bones whose inheritance
is not Full."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from motion_helpers import at_frame, cube, keys, reimport, sample, worst
from test_export_common import export

EXACT = 1e-5  # of the model's size


def scene_fps() -> float:
    render = bpy.context.scene.render
    return render.fps / render.fps_base


# --- case 12: a few keys between frames keep the frame rate ----------------------------------------


def mover(extra=(5.5,)) -> bpy.types.Object:
    """A cube with LINEAR location keys at frames 1..10 (x = 0.3 f), and keys at ``extra``
    frames with y = 1 (between whole frames)."""
    ob = cube("Mover")
    frames = sorted([*range(1, 11), *extra])
    keys(ob, "location", [(f, (0.3 * f, 1.0 if f in extra else 0.0, 0.0)) for f in frames])
    return ob


@pytest.mark.parametrize("extra", [(5.5,), (5.5, 7.5)])
def test_a_half_frame_key_keeps_the_scene_at_24_fps(addon, clean_scene, xdir, extra):
    mover(extra)
    probes = [1, 3, 5, 5.25, 5.5, 6, 7.5, 10]
    want = sample(["Mover"], probes)
    path = xdir / "mover.x"
    at_frame(1)
    export(addon, path)
    result = reimport(addon, path)
    assert scene_fps() == 24  # not 48: the keys on whole frames decide
    n = 10 + len(extra)
    line = next(i for i in result.infos if "Animation time base" in i)
    assert f"scene set to 24 fps: 10 of {n} key times are on its 200-tick grid" in line or \
        "every key on a whole frame" in line
    got = sample(["Mover"], probes)
    err, frame, _ = worst(want, got)  # frame for frame, not only at equal times
    assert err <= EXACT, f"frame {frame}: {err:.3g}"


def test_a_true_48_fps_file_still_plays_at_48(addon, clean_scene, xdir):
    ob = cube("Mover")
    keys(ob, "location", [(f, (0.3 * f, 0.0, 0.0)) for f in np.arange(1, 11, 0.5)])
    want = sample(["Mover"], [1, 2.5, 5, 10])
    path = xdir / "half.x"
    export(addon, path)
    reimport(addon, path)
    assert scene_fps() == 48
    # Frame f at 24 fps is frame 2 f at 48 fps.
    got = {f: {"Mover": sample(["Mover"], [2 * f])[2 * f]["Mover"]} for f in want}
    assert worst(want, got)[0] <= EXACT
