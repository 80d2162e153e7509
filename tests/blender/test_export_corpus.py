"""Corpus round trip: for every corpus file that imports, export(import(file)) then import
gives the same Blender data as the first import.

Compared per object: name, type, parent, world matrix; per mesh: the set of world vertex
positions (the export splits vertices where corners differ, so counts may grow), face
count, corner count, UV layer count; per material slot: Principled values and the
texture's file name. Written as `bin` with 64-bit floats so that nothing is lost to
formatting; one text pass runs on a few small files.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import bpy
import numpy as np
import pytest
from test_export_common import export, material_values, mod

CORPUS = Path(os.environ.get("IO_SCENE_X_CORPUS", "/work/shared/corpus"))
FILES = sorted(p for p in CORPUS.rglob("*") if p.is_file() and p.suffix.lower() == ".x") if CORPUS.is_dir() \
    else []


def _rel(p: Path) -> str:
    return str(p.relative_to(CORPUS))


def snapshot() -> dict:
    bpy.context.view_layer.update()
    dg = bpy.context.evaluated_depsgraph_get()
    out = {}
    for ob in bpy.data.objects:
        e = {"type": ob.type, "parent": ob.parent.name if ob.parent else None,
             "parent_bone": ob.parent_bone if ob.parent_type == "BONE" else "",
             "world": np.array(ob.matrix_world)}
        if ob.type == "MESH":
            me = ob.data
            co = np.empty(len(me.vertices) * 3, np.float32)
            me.vertices.foreach_get("co", co)
            mw = e["world"]
            w = co.reshape(-1, 3).astype(np.float64) @ mw[:3, :3].T + mw[:3, 3]
            e["positions"] = np.unique(np.round(w, 3), axis=0)
            e["faces"] = len(me.polygons)
            e["corners"] = len(me.loops)
            e["uv_layers"] = len(me.uv_layers)
            e["colors"] = len(me.color_attributes)
            # 1-, 3- and 4-float texture coordinate sets (cube maps) the importer keeps as attributes
            e["point_sets"] = sorted((a.name, a.data_type) for a in me.attributes
                                     if re.match(r"TEXCOORD\d+$", a.name) and a.domain == "POINT")
            mats = []
            for slot in ob.material_slots:
                if slot.material is None:
                    mats.append(None)
                    continue
                v = material_values(slot.material)
                v["image"] = os.path.basename(v["image"]).lower() if v["image"] else None
                mats.append(v)
            e["materials"] = mats
            if any(m.type == "ARMATURE" for m in ob.modifiers):
                # what the skin shows: SkinWeights and offsets must reproduce it
                ob_eval = ob.evaluated_get(dg)
                dm = ob_eval.to_mesh()
                try:
                    dco = np.empty(len(dm.vertices) * 3, np.float32)
                    dm.vertices.foreach_get("co", dco)
                finally:
                    ob_eval.to_mesh_clear()
                dw = dco.reshape(-1, 3).astype(np.float64) @ mw[:3, :3].T + mw[:3, 3]
                e["deformed"] = np.unique(np.round(dw, 3), axis=0)
        if ob.type == "ARMATURE":
            e["bones"] = sorted(b.name for b in ob.data.bones)
        out[ob.name] = e
    return out


def import_x(addon, path):
    bpy.ops.wm.read_homefile(use_empty=True)
    return mod(addon, "importer").import_file(bpy.context, str(path))


RENAMED = re.compile(r"^object name '(.*)' (?:is not a valid \.x identifier|is already used); "
                     r"written as '(.*)'$")


def renames(warnings: list[str]) -> dict[str, str]:
    """Blender name -> written name, from the exporter's one warning per changed name."""
    return {m.group(1): m.group(2) for m in map(RENAMED.match, warnings) if m}


def _cells(p: np.ndarray) -> np.ndarray:
    q = np.round(p * 1000).astype(np.int64) + (1 << 20)
    return (q[:, 0] << 42) | (q[:, 1] << 21) | q[:, 2]


def close_sets(pa: np.ndarray, pb: np.ndarray, what: str) -> None:
    """Two point sets rounded to 1e-3 are equal, up to a neighbouring cell at a rounding edge."""
    if pa.shape == pb.shape and np.array_equal(pa, pb):
        return
    steps = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)]) * 1e-3
    for x, y, label in ((pa, pb, "missing"), (pb, pa, "extra")):
        cells = _cells(y)
        found = np.zeros(len(x), dtype=bool)
        for d in steps:
            found |= np.isin(_cells(x + d), cells)
        assert found.all(), f"{what}: {int((~found).sum())} points {label}, e.g. {x[~found][:3]}"


def compare(first: dict, second: dict, atol: float, renamed: dict[str, str] | None = None) -> None:
    # Names the format does not allow ('-', '.', spaces) come back as the exporter wrote them.
    renamed = renamed or {}
    first = {renamed.get(n, n): {**e, "parent": renamed.get(e["parent"], e["parent"])}
             for n, e in first.items()}
    for e in first.values():
        # A mesh whose faces were all degenerate is written as a frame without a mesh
        # (with a warning), so it comes back as an empty.
        if e["type"] == "MESH" and e["faces"] == 0:
            e["type"] = "EMPTY"
    assert sorted(second) == sorted(first)
    for name, a in first.items():
        b = second[name]
        assert (b["type"], b["parent"]) == (a["type"], a["parent"]), name
        scale = max(1.0, float(np.abs(a["world"][:3, 3]).max()))
        if abs(np.linalg.det(a["world"][:3, :3])) < 1e-9:
            # A zero-scaled axis (scene.x's Camera): Blender's loc/rot/scale decomposition of
            # such a matrix is not unique, so only the translation is stable through an import.
            np.testing.assert_allclose(b["world"][:3, 3], a["world"][:3, 3], atol=atol * scale, err_msg=name)
        else:
            np.testing.assert_allclose(b["world"], a["world"], atol=atol * scale, err_msg=name)
        if a["type"] == "ARMATURE":
            assert sorted(renamed.get(n, n) for n in a["bones"]) == b["bones"], name
        if a["type"] != "MESH":
            continue
        assert ("deformed" in a) == ("deformed" in b), name
        if "deformed" in a:
            close_sets(a["deformed"], b["deformed"], f"{name} skinned")
        assert (b["faces"], b["corners"], b["uv_layers"], b["colors"], b["point_sets"]) == \
            (a["faces"], a["corners"], a["uv_layers"], a["colors"], a["point_sets"]), name
        close_sets(a["positions"], b["positions"], name)
        assert len(b["materials"]) == len(a["materials"]), name
        for ma, mb in zip(a["materials"], b["materials"], strict=True):
            if ma is None or mb is None:
                assert ma is mb or (mb is not None and ma is None), name
                continue
            assert mb["image"] == ma["image"], name
            for key in ("base", "alpha", "tint", "emission"):
                np.testing.assert_allclose(mb[key], ma[key], atol=2e-4, err_msg=f"{name} {key}")
            np.testing.assert_allclose(mb["roughness"], ma["roughness"], atol=2e-3, err_msg=name)
            np.testing.assert_allclose(mb["specular"], ma["specular"], atol=2e-3, err_msg=name)


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=_rel)
def test_corpus_round_trip(addon, clean_scene, tmp_path, path):
    xfile_error = mod(addon, "xfile_core.errors").XFileError
    try:
        import_x(addon, path)
    except xfile_error:
        pytest.skip("the importer rejects this file (bad input by design)")
    first = snapshot()
    out = tmp_path / "again.x"
    result = export(addon, out, format="bin", float_size=64)
    import_x(addon, out)
    # 1e-4 relative: bones pass through Blender's float32 head/tail/roll storage on every import
    compare(first, snapshot(), 1e-4, renames(result.warnings))


SMALL_TEXT = [p for p in FILES if p.stat().st_size < 60_000][:6]


@pytest.mark.parametrize("path", SMALL_TEXT, ids=_rel)
def test_corpus_round_trip_text(addon, clean_scene, tmp_path, path):
    xfile_error = mod(addon, "xfile_core.errors").XFileError
    try:
        import_x(addon, path)
    except xfile_error:
        pytest.skip("the importer rejects this file (bad input by design)")
    first = snapshot()
    out = tmp_path / "again.x"
    result = export(addon, out, format="txt")
    import_x(addon, out)
    compare(first, snapshot(), 1e-4, renames(result.warnings))
