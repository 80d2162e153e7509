# SPDX-License-Identifier: GPL-3.0-or-later
"""The operators end to end: properties reach the importer/exporter, reports reach the user."""

from __future__ import annotations

import shutil

import bpy
import pytest


@pytest.fixture
def sample_dir(sample_x, xdir):
    for name in (sample_x.name, "checker.bmp"):
        shutil.copy(sample_x.parent / name, xdir / name)
    return xdir


@pytest.mark.needs_importer
def test_invoke_in_background_imports(addon, import_file, clean_scene, sample_dir):
    # invoke_popup: with no window it executes directly.
    result = bpy.ops.import_scene.directx_x('INVOKE_DEFAULT', filepath=str(sample_dir / "sample.x"))
    assert result == {'FINISHED'}
    assert [o.data.name for o in clean_scene.objects if o.type == 'MESH'] == ["Body"]


@pytest.mark.needs_importer
def test_import_scale_reaches_the_importer(addon, import_file, clean_scene, sample_dir):
    def mesh_height(scale: float) -> float:
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.import_scene.directx_x(filepath=str(sample_dir / "sample.x"), global_scale=scale)
        bpy.context.view_layer.update()
        ob = next(o for o in bpy.context.scene.objects if o.type == 'MESH')
        zs = [(ob.matrix_world @ v.co).z for v in ob.data.vertices]
        return max(zs) - min(zs)

    assert mesh_height(3.0) == pytest.approx(3.0 * mesh_height(1.0), rel=1e-5)


@pytest.mark.needs_exporter
@pytest.mark.parametrize(("fmt", "size", "header"), [("bin", "64", b"xof 0303bin 0064"),
                                                     ("tzip", "32", b"xof 0303tzip0032")])
def test_export_properties_reach_the_writer(addon, export_file, clean_scene, xdir, fmt, size, header):
    bpy.ops.mesh.primitive_cube_add()
    path = xdir / "cube.x"
    assert bpy.ops.export_scene.directx_x(filepath=str(path), format=fmt, float_size=size) == {'FINISHED'}
    assert path.read_bytes()[:16] == header
    assert len(addon.xfile_core.read_file(str(path)).all_meshes()) == 1


@pytest.mark.needs_exporter
def test_export_warning_is_reported_once(addon, export_file, clean_scene, xdir, capfd):
    capfd.readouterr()
    assert bpy.ops.export_scene.directx_x(filepath=str(xdir / "empty.x")) == {'FINISHED'}
    out = capfd.readouterr()
    reports = [line for line in (out.out + out.err).splitlines() if "nothing to export" in line]
    assert len(reports) == 1
    assert reports[0].startswith("Warning")


@pytest.mark.needs_exporter
def test_collection_exporter_writes_only_its_collection(addon, export_file, clean_scene, xdir):
    col = bpy.data.collections.new("Props")
    clean_scene.collection.children.link(col)
    bpy.ops.mesh.primitive_cube_add()  # in the scene collection: not exported
    ob = bpy.data.objects.new("Crate", bpy.data.meshes.new("CrateMesh"))
    ob.data.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    col.objects.link(ob)
    with bpy.context.temp_override(collection=col):
        bpy.ops.collection.exporter_add(name="IO_FH_directx_x")
        path = xdir / "props.x"
        col.exporters[0].export_properties.filepath = str(path)
        assert bpy.ops.collection.exporter_export(index=0) == {'FINISHED'}
    meshes = addon.xfile_core.read_file(str(path)).all_meshes()
    assert len(meshes) == 1
    assert len(meshes[0].faces) == 1


@pytest.mark.needs_exporter
def test_five_renamed_cubes_are_one_warning(addon, export_file, clean_scene, xdir, capfd):
    for i in range(5):
        bpy.ops.mesh.primitive_cube_add(location=(3 * i, 0, 0))
        bpy.context.object.name = f"Cube.{i:03d}"
    capfd.readouterr()
    path = xdir / "cubes.x"
    assert bpy.ops.export_scene.directx_x(filepath=str(path)) == {'FINISHED'}
    out = capfd.readouterr()
    reports = [line for line in (out.out + out.err).splitlines() if "identifier" in line]
    # Five objects and the meshes Cube.001..Cube.004 (Blender named them): one line for all nine.
    assert reports == ["Warning: 9 names changed to valid, unique .x identifiers (5 objects, 4 meshes), "
                       "e.g. object 'Cube.000' written as 'Cube_000' (it has '.', which D3DX "
                       "(Wine's d3dxof) reads in no text name)"]
    frames = sorted(f.name for f, _ in addon.xfile_core.read_file(str(path)).all_frames())
    assert frames == [f"Cube_{i:03d}" for i in range(5)]
    # Irrlicht and Assimp read '.' in a name: for them Blender's names stay as they are.
    path = xdir / "cubes_irr.x"
    assert bpy.ops.export_scene.directx_x(filepath=str(path), target="IRRLICHT") == {'FINISHED'}
    out = capfd.readouterr()
    assert not [line for line in (out.out + out.err).splitlines() if "identifier" in line]
    frames = sorted(f.name for f, _ in addon.xfile_core.read_file(str(path)).all_frames())
    assert frames == [f"Cube.{i:03d}" for i in range(5)]


TEMPLATE_ONLY = b"\ntemplate Extra {\n <11111111-2222-3333-4444-555555555555>\n DWORD n;\n}\n"


@pytest.mark.needs_importer
@pytest.mark.parametrize("body", [b"", TEMPLATE_ONLY])
def test_a_file_with_only_a_header_says_so(addon, import_file, clean_scene, xdir, capfd, body):
    path = xdir / "empty.x"
    path.write_bytes(b"xof 0303txt 0032\n" + body)
    result = import_file(bpy.context, str(path))
    assert result.objects == []
    assert result.warnings == ["empty.x: the file has no frames, meshes or animation; nothing was imported"]
    capfd.readouterr()
    assert bpy.ops.import_scene.directx_x(filepath=str(path)) == {'FINISHED'}
    out = capfd.readouterr()
    assert "Warning: empty.x: the file has no frames, meshes or animation" in out.out + out.err
    assert len(clean_scene.objects) == 0
