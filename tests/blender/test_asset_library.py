# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert --asset-library: a folder of corpus files and an entity become a Blender asset library.

One run (scripts/x_convert.py in its own process, as a user runs it) makes the library the
tests look at through ``bpy.data.libraries.load(..., assets_only=True)``: one collection
asset per model, named after it, with a preview that shows the model as a render of the
imported model does, its catalog, tags and description, its images beside it (still found
after the library is copied elsewhere), and the same objects, armature and actions as an
import of the ``.x``. Shards of a run make the same library as the run, a second run skips
what is there, and ``--register`` adds the library to the preferences of a throw-away user.
"""

from __future__ import annotations

import ast
import importlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

pytestmark = [pytest.mark.needs_importer, pytest.mark.slow]

CORPUS_FILES = {
    "animals/tiger.x": "directx-sdk-legacy-samples/Media/Tiger/tiger.x",  # textured (tiger.bmp), static
    # skinned, its gun.png missing
    "props/pistol.x": "blitz3d/_release/samples/zenith/scare/models/pistol/pistol.x",
    "props/air/heli.x": "directx-sdk-legacy-samples/Media/misc/heli.x",  # a hierarchy of nine meshes
}
LOCATOR = b"xof 0303txt 0032\nFrame Locator { FrameTransformMatrix { 1,0,0,0, 0,1,0,0, 0,0,1,0, 0,2,0,1;; } }"
ENTITY = ";header\ndesc = Sample (walker)\nmodel = sample.x\nscale = 100\nanim0 = 0,4800\nanim1 = 4800,9600\n"
SIZE, SAMPLES = 96, 4
TAGS = {"tiger": ["static", "textured", "txt"], "pistol": ["animated", "skinned", "txt"],
        "heli": ["static", "txt"], "sample": ["animated", "skinned", "textured", "txt"],
        "walker": ["animated", "skinned", "textured", "txt", "entity"], "locator": ["static", "txt"]}


def make_archive(root: Path, corpus: Path, samples: Path) -> Path:
    """The corpus files in folders, the sample with its texture and an entity over it, a corrupt file."""
    for rel, src in CORPUS_FILES.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(corpus / src, root / rel)
    shutil.copy(samples / "checker.bmp", root / "animals" / "tiger.bmp")  # the name tiger.x gives
    (root / "people").mkdir()
    for name in ("sample.x", "checker.bmp"):
        shutil.copy(samples / name, root / "people" / name)
    (root / "people" / "walker.fpe").write_text(ENTITY, encoding="ascii")
    (root / "props" / "locator.x").write_bytes(LOCATOR)  # a frame and no mesh: an asset without a preview
    (root / "broken").mkdir()
    (root / "broken" / "corrupt.x").write_bytes(b"xof 0303txt 0032\nFrame f { FrameTransformMatrix { 1.0, 2")
    return root


def x_convert(repo_root: Path, *argv, env: dict | None = None, wait: bool = True):
    cmd = [sys.executable, str(repo_root / "scripts" / "x_convert.py"), *map(str, argv)]
    full = {**os.environ, **(env or {})}
    if not wait:
        return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=full)
    return subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=600, env=full)


@pytest.fixture(scope="module")
def built(tmp_path_factory, repo_root, corpus_dir):
    """(archive, library, report, completed run) of one run over the archive."""
    base = tmp_path_factory.mktemp("asset-library")
    archive = make_archive(base / "archive", corpus_dir, repo_root / "samples")
    library, report = base / "library", base / "report.json"
    proc = x_convert(repo_root, "--asset-library", library, "--entities", "--preview-size", SIZE,
                     "--preview-samples", SAMPLES, "--report", report, archive)
    return archive, library, json.loads(report.read_text()), proc


def by_name(report: dict) -> dict[str, dict]:
    return {r["asset"]["name"]: r for r in report["records"] if r["status"] == "ok"}


def load_asset(blend: Path, name: str, link: bool = False):
    """The collection asset ``name`` of ``blend``, appended (or linked) into an empty scene."""
    bpy.ops.wm.read_homefile(use_empty=True)
    with bpy.data.libraries.load(str(blend), link=link, assets_only=True) as (_, dst):
        dst.collections = [name]
    col = dst.collections[0]
    bpy.context.scene.collection.children.link(col)
    return col


def listed_assets(blend: Path) -> dict[str, list[str]]:
    with bpy.data.libraries.load(str(blend), assets_only=True) as (src, _):
        return {k: list(v) for k in dir(src) if isinstance(v := getattr(src, k), list) and v}


def test_one_collection_asset_per_model_named_after_it(built):
    _, library, report, proc = built
    assert proc.returncode == 1, proc.stderr  # the corrupt file
    assert proc.stdout.splitlines()[-3] == "6 of 7 converted (1 failed)"
    assert report["library"] == str(library.resolve()) and report["blender"] == bpy.app.version_string
    failed = [r for r in report["records"] if r["status"] == "failed"]
    assert [Path(r["input"]).name for r in failed] == ["corrupt.x"] and "corrupt.x:2:" in failed[0]["reason"]
    assets = by_name(report)
    assert sorted(assets) == sorted(TAGS)
    where = {name: Path(r["output"]).relative_to(library).as_posix() for name, r in assets.items()}
    assert where == {"tiger": "animals/tiger.blend", "pistol": "props/pistol.blend",
                     "locator": "props/locator.blend",
                     "heli": "props/air/heli.blend", "sample": "people/sample.blend",
                     "walker": "people/walker.blend"}
    for name, rel in where.items():
        assert listed_assets(library / rel) == {"collections": [name]}
        assert (assets[name]["asset"]["preview_seconds"] is None) == (name == "locator")
    assert "the model has no mesh to render: the asset has no preview" in assets["locator"]["warnings"]
    assert not [p for p in library.rglob("*") if p.name.startswith(".xtmp")]  # nothing half-written


def test_catalogs_tags_and_descriptions(built, addon):
    _, library, report, _ = built
    catalogs = importlib.import_module(addon.__name__ + ".cli.library.catalogs")
    found = catalogs.read(library)
    assert {c.path for c in found.values()} == {"animals", "people", "props", "props/air"}
    for name, rec in by_name(report).items():
        blend = Path(rec["output"])
        col = load_asset(blend, name, link=True)
        data = col.asset_data
        folder = blend.parent.relative_to(library).as_posix()
        assert found[data.catalog_id].path == folder, name  # the catalog is the .blend's folder
        assert data.catalog_id == catalogs.catalog_id(folder) == rec["asset"]["catalog_id"]
        assert [t.name for t in data.tags] == TAGS[name]
        assert data.description == rec["asset"]["description"]
    text = {name: rec["asset"]["description"] for name, rec in by_name(report).items()}
    assert text["tiger"].startswith("Source: animals/tiger.x (DirectX .x, txt, 64-bit floats). 602 triangles")
    assert "9 meshes" in text["heli"] and "No animation." in text["heli"]
    assert "5 bones. Animation sets: Wave (48 frames, 2.00 s), Bob (48 frames, 2.00 s)." in text["sample"]
    assert text["walker"].startswith("Source: people/walker.fpe, an FPS Creator / GameGuru entity over "
                                     "sample.x")
    assert text["walker"].endswith("2 clip ranges as muted NLA strips. Entity: desc = Sample (walker); "
                                   "scale = 100.")


def test_previews_show_the_model_as_a_render_of_the_import_does(built, addon, import_file):
    _, library, report, _ = built
    preview = importlib.import_module(addon.__name__ + ".blender.preview")
    import_fpe = importlib.import_module(addon.__name__ + ".fpe.build").import_fpe
    options = importlib.import_module(addon.__name__ + ".importer.options").ImportOptions
    for name, rec in by_name(report).items():
        col = load_asset(Path(rec["output"]), name, link=True)
        px = preview.preview_pixels(col)
        if name == "locator":  # nothing to render
            assert px is None
            continue
        assert px is not None and px.shape == (SIZE, SIZE, 4) and col.preview.is_image_custom, name
        # The same model imported here and rendered at the same frame with the same settings.
        bpy.ops.wm.read_homefile(use_empty=True)
        src = rec["input"]
        objects = (import_fpe(bpy.context, src, options()) if src.endswith(".fpe")
                   else import_file(bpy.context, src, options())).objects
        frame = preview.preview_frame(objects)
        assert frame == rec["asset"]["frame"] or frame is None, name
        if frame is not None:
            bpy.context.scene.frame_set(frame)
        ref, _ = preview.render_pixels(bpy.context.scene, objects, SIZE, SAMPLES)
        model, background = px[..., 3] > 0.5, px[..., 3] < 0.01
        assert 0.05 < model.mean() < 0.95 and background.mean() > 0.05, name
        # Where the model is, its pixels are not the (transparent) background, and its outline
        # is the imported model's.
        assert np.abs(px[model] - px[background].mean(axis=0)).max(axis=1).mean() > 0.3, name
        ref_model = ref[..., 3] > 0.5
        assert (model & ref_model).sum() / (model | ref_model).sum() > 0.97, name
        assert np.abs(px[..., :3] - ref[..., :3])[model & ref_model].mean() < 0.03, name
        ys, xs = np.nonzero(model)
        assert max(np.ptp(ys), np.ptp(xs)) + 1 > 0.6 * SIZE, name  # framed, not a speck
    tiger = preview.preview_pixels(load_asset(library / "animals/tiger.blend", "tiger", link=True))
    colours = tiger[tiger[..., 3] > 0.5, :3]
    assert colours.std(axis=0).max() > 0.1  # the checker texture shows, not a flat colour


def test_images_beside_the_blend_also_when_the_library_is_moved(built, tmp_path):
    _, library, report, _ = built
    assert (library / "animals" / "tiger.bmp").read_bytes()[:2] == b"BM"
    assert (library / "people" / "checker.bmp").is_file()
    assert not (library / "people" / "checker_1.bmp").exists()  # sample and walker share it
    pistol = by_name(report)["pistol"]
    assert any("gun.png" in w and "beside its .blend" in w for w in pistol["warnings"])
    moved = tmp_path / "elsewhere" / "lib"
    shutil.copytree(library, moved)
    for name, rec in by_name(report).items():
        blend = moved / Path(rec["output"]).relative_to(library)
        col = load_asset(blend, name)
        images = {n.image for ob in col.all_objects if ob.type == "MESH" for m in ob.data.materials if m
                  for n in m.node_tree.nodes if n.type == "TEX_IMAGE" and n.image}
        real = [i for i in images if i.name != "gun.png"]
        assert len(real) == (name in ("tiger", "sample", "walker")), name
        for img in real:
            path = Path(bpy.path.abspath(img.filepath)).resolve()
            assert path.parent == blend.parent.resolve() and tuple(img.size) == (64, 64), (name, img.filepath)
        bpy.ops.wm.open_mainfile(filepath=str(blend))
        for img in bpy.data.images:
            if img.name != "gun.png":
                assert img.filepath.startswith("//") and tuple(img.size) == (64, 64), (name, img.filepath)


def _fcurves(action) -> int:
    if getattr(action, "layers", None):
        return sum(len(bag.fcurves) for layer in action.layers for strip in layer.strips
                   for bag in strip.channelbags)
    return len(action.fcurves) if hasattr(action, "fcurves") else 0


def dump(objects, frame: int) -> dict:
    """What a model brings, by name: objects (placed at ``frame``), bones, actions and their NLA
    tracks, materials."""
    bpy.context.scene.frame_set(frame)  # appended objects have no evaluated matrices before
    obs = sorted(objects, key=lambda o: o.name)
    actions = {}
    anim = []
    for ob in obs:
        ad = ob.animation_data
        if ad is None:
            continue
        anim.append((ob.name, ad.action.name if ad.action else "",
                     [(t.name, t.mute, [(s.name, s.frame_start, s.frame_end) for s in t.strips])
                      for t in ad.nla_tracks]))
        for a in [ad.action, *(s.action for t in ad.nla_tracks for s in t.strips)]:
            if a is not None:
                actions[a.name] = (tuple(a.frame_range), _fcurves(a), sorted(a.keys()))
    return {
        "objects": [(o.name, o.type, o.parent.name if o.parent else "", o.parent_type, o.parent_bone,
                     np.round(np.array(o.matrix_world), 4).tolist(), sorted(o.keys())) for o in obs],
        "bones": [(o.name, [(b.name, b.parent.name if b.parent else "",
                             np.round(np.array(b.matrix_local), 4).tolist()) for b in o.data.bones])
                  for o in obs if o.type == "ARMATURE"],
        "anim": anim, "actions": sorted(actions.items()),
        "meshes": [(o.name, len(o.data.vertices), len(o.data.polygons),
                    [m.name for m in o.data.materials if m]) for o in obs if o.type == "MESH"],
    }


def test_appending_an_asset_gives_what_importing_the_x_gives(built, addon, import_file):
    _, _, report, _ = built
    import_fpe = importlib.import_module(addon.__name__ + ".fpe.build").import_fpe
    options = importlib.import_module(addon.__name__ + ".importer.options").ImportOptions
    for name, rec in by_name(report).items():
        col = load_asset(Path(rec["output"]), name)
        appended = dump(col.all_objects, rec["asset"]["frame"])
        bpy.ops.wm.read_homefile(use_empty=True)
        src = rec["input"]
        result = (import_fpe(bpy.context, src, options()) if src.endswith(".fpe")
                  else import_file(bpy.context, src, options()))
        imported = dump(result.objects, rec["asset"]["frame"])
        assert appended == imported, name
        assert len(appended["objects"]) == rec["counts"]["objects"]
    assert rec  # the loop ran


def test_the_contact_sheet_shows_every_asset(built, addon):
    library = built[1]
    png = importlib.import_module(addon.__name__ + ".common.png")
    sheet_mod = importlib.import_module(addon.__name__ + ".cli.library.contact_sheet")
    sheet = png.decode_png((library / "index.png").read_bytes())
    grid = sheet_mod.layout(6, SIZE)
    assert sheet.shape == (grid.size[1], grid.size[0], 4)
    preview = importlib.import_module(addon.__name__ + ".blender.preview")
    # The tiles in the order of the .blend files' paths, each its asset's preview.
    order = ["animals/tiger.blend", "people/sample.blend", "people/walker.blend", "props/air/heli.blend",
             "props/locator.blend", "props/pistol.blend"]
    for i, rel in enumerate(order):
        name = Path(rel).stem
        pixels = preview.preview_pixels(load_asset(library / rel, name, link=True))
        x, y = grid.origin(i)
        tile = sheet[y:y + grid.tile, x:x + grid.tile, :3]
        assert np.array_equal(tile, sheet_mod.tile_image(pixels, grid.tile)), rel
        grey = np.array(sheet_mod.TILE_BACKGROUND)
        drawn = (np.abs(tile.astype(int) - grey).max(axis=2) > 8).mean()
        assert drawn > 0.03 if name != "locator" else drawn == 0, rel  # a model, or an empty tile
        label = sheet[y + grid.tile:y + grid.cell[1] - sheet_mod.PAD, x:x + grid.tile, :3]
        assert (label == sheet_mod.NAME_COLOR).all(axis=2).any(), rel  # and its name under it


def test_shards_make_the_library_of_one_run_and_a_second_run_skips_it(repo_root, corpus_dir, tmp_path, addon):
    archive = make_archive(tmp_path / "archive", corpus_dir, repo_root / "samples")
    whole, sharded = tmp_path / "whole", tmp_path / "sharded"
    common = ("--entities", "--no-previews", archive)
    procs = [x_convert(repo_root, "--asset-library", sharded, "--shard", f"{i}/2", *common, wait=False)
             for i in (1, 2)]
    run = x_convert(repo_root, "--asset-library", whole, "--jobs", "2", "--report", tmp_path / "r.json",
                    *common)
    outs = [p.communicate(timeout=600) for p in procs]
    assert run.returncode == 1 and [p.returncode for p in procs].count(1) == 1, outs
    blends = {lib: sorted(p.relative_to(lib).as_posix() for p in lib.rglob("*.blend"))
              for lib in (whole, sharded)}
    assert blends[whole] == blends[sharded] and len(blends[whole]) == 6
    cats = "blender_assets.cats.txt"
    assert (whole / cats).read_bytes() == (sharded / cats).read_bytes()
    for rel in blends[whole]:
        a, b = (listed_assets(lib / rel) for lib in (whole, sharded))
        assert a == b
        ids = [load_asset(lib / rel, a["collections"][0], link=True).asset_data.catalog_id
               for lib in (whole, sharded)]
        assert ids[0] == ids[1] != "00000000-0000-0000-0000-000000000000"
    assert load_asset(whole / "animals/tiger.blend", "tiger", link=True).preview is None  # --no-previews
    records = json.loads((tmp_path / "r.json").read_text())["records"]
    assert all(r["asset"]["preview_seconds"] is None for r in records if r["status"] == "ok")
    # Run again: what is there is skipped, the catalogs stay, the sheet still shows everything.
    before = (whole / cats).read_bytes()
    again = x_convert(repo_root, "--asset-library", whole, *common)
    assert again.returncode == 1 and "0 of 7 converted (6 skipped, 1 failed)" in again.stdout, again.stderr
    assert (whole / cats).read_bytes() == before
    assert "sheets: 6 assets in" in again.stdout


@pytest.mark.skipif(bpy.app.version >= (5, 0, 0), reason="4.x refuses; 5.x registers (the test below)")
def test_register_is_refused_by_the_4x_module_with_the_steps_by_hand(repo_root, sample_x, tmp_path):
    proc = x_convert(repo_root, "--asset-library", tmp_path / "lib", "--register", "Game", sample_x)
    assert proc.returncode == 2
    assert "cannot read the saved preferences" in proc.stderr
    assert "Edit > Preferences > File Paths > Asset Libraries" in proc.stderr
    assert not (tmp_path / "lib").exists()


@pytest.mark.skipif(bpy.app.version < (5, 0, 0), reason="the 4.x module cannot read saved preferences")
def test_register_adds_the_library_once_and_keeps_the_users_preferences(repo_root, sample_x, tmp_path):
    # A throw-away user: never the real preferences (HOME too, should anything fall back on it).
    env = {"BLENDER_USER_RESOURCES": str(tmp_path / "user"), "HOME": str(tmp_path / "home"),
           "IO_SCENE_X_ISOLATED_RESOURCES": ""}
    child = {k: v for k, v in {**os.environ, **env}.items() if v}
    other = tmp_path / "other"
    other.mkdir()
    save = ("import bpy, sys; p = bpy.context.preferences; p.view.ui_scale = 1.25; "
            "p.filepaths.asset_libraries.new(name='Other', directory=sys.argv[1]); "
            "bpy.ops.wm.save_userpref()")
    subprocess.run([sys.executable, "-c", save, str(other)], env=child, check=True, timeout=300,
                   capture_output=True)
    library = tmp_path / "lib"
    for _ in range(2):
        proc = x_convert(repo_root, "--asset-library", library, "--no-previews", "--register", "Game",
                         sample_x, env=env)
        assert proc.returncode == 0, proc.stderr
        assert "register: " in proc.stdout and str(tmp_path / "user") in proc.stdout
    show = ("import bpy; bpy.ops.wm.read_userpref(); p = bpy.context.preferences; print('PREFS', "
            "p.view.ui_scale, [(x.name, x.path, x.import_method) for x in p.filepaths.asset_libraries])")
    read = subprocess.run([sys.executable, "-c", show], env=child, check=True, timeout=300,
                          capture_output=True, text=True)
    line = next(ln for ln in read.stdout.splitlines() if ln.startswith("PREFS"))
    assert line.startswith("PREFS 1.25 ")
    libs = ast.literal_eval(line.split(" ", 2)[2])
    assert [lb[:2] for lb in libs if lb[0] == "Other"] == [("Other", str(other))]  # kept
    assert [lb for lb in libs if lb[0] == "Game"] == [("Game", str(library.resolve()), "APPEND")]  # once


def test_a_catalog_file_blender_would_not_read_is_left_as_it_is(repo_root, sample_x, tmp_path):
    library, archive = tmp_path / "lib", tmp_path / "in"
    library.mkdir()
    cats = library / "blender_assets.cats.txt"
    cats.write_text("my notes, not catalogs\n", encoding="utf-8")
    (archive / "people").mkdir(parents=True)
    for name in ("sample.x", "checker.bmp"):
        shutil.copy(sample_x.parent / name, archive / "people" / name)
    proc = x_convert(repo_root, "--asset-library", library, "--no-previews", archive)
    assert proc.returncode == 1 and "1 of 1 converted" in proc.stdout
    assert "the catalogs could not be merged" in proc.stderr and "left as it is" in proc.stderr
    assert cats.read_text(encoding="utf-8") == "my notes, not catalogs\n"
    assert (library / "people" / "sample.blend").is_file() and (library / "index.png").is_file()
