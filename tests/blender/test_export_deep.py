"""A hierarchy thousands of frames deep exports and reads back (no recursion anywhere)."""

from __future__ import annotations

import importlib

import bpy
import numpy as np
from test_import_support import import_text

TRI = "3; 0.0;0.0;0.0;, 0.0;1.0;0.0;, 1.0;0.0;0.0;; 1; 3;0,1,2;;"
MOVE_X = "1,0,0,0, 0,1,0,0, 0,0,1,0, 1,0,0,1;;"


def test_deep_hierarchy_round_trip(addon, clean_scene, xdir):
    depth = 1500
    body = "".join(f"Frame F{i} {{ FrameTransformMatrix {{ {MOVE_X} }}\n" for i in range(depth))
    body += f"Mesh Tip {{ {TRI} }}\n" + "}\n" * depth
    import_text(addon, xdir, body)
    exporter = importlib.import_module(addon.__name__ + ".exporter")
    out = xdir / "deep_out.x"
    exporter.export_file(bpy.context, str(out), exporter.ExportOptions(format="bin"))
    xfile = importlib.import_module(addon.__name__ + ".xfile_core")
    scene = xfile.read_file(out)
    chain = [f for f, _ in scene.all_frames()]
    assert len(chain) == depth
    deepest = chain[-1]
    assert deepest.name == f"F{depth - 1}" and len(deepest.meshes) == 1
    world = np.eye(4)
    for frame in reversed(chain):
        world = world @ frame.matrix if frame is not deepest else frame.matrix @ world
    np.testing.assert_allclose(sum(f.matrix[3, 0] for f in chain), depth, atol=1e-3)
