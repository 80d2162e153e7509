# SPDX-License-Identifier: GPL-3.0-or-later
"""Sets on One Timeline: the AnimationSets one after another in frame numbers, for Irrlicht/Luanti.

Irrlicht 1.8 and Luanti append every AnimationSet's keys to one timeline per joint and play
clips by frame range (``object:set_animation({x = first, y = last}, fps)``). With the option
each set starts one frame after the previous one ends; the ranges are in the export report and
in ``NAME.clips.json``. The bundled sample (sets Wave and Bob, each moving different bones)
is imported, exported with the option, and Irrlicht's vertices at the middle of each clip must
be Blender's deformed mesh for that action at the same point of it.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import bpy
import interop_clients as clients
import numpy as np
import pytest
from mathutils import Euler
from test_export_common import cube_object, export, mod
from test_interop import blender_points, nearest_distance, rig_scene

import xfile_core

SAMPLE = Path(__file__).resolve().parents[2] / "samples" / "sample.x"
TOL = 1e-5  # of the model's size


def set_ranges(path: Path) -> list[tuple[str, int, int]]:
    """(name, first, last key time) of every AnimationSet of the file, by our own reader."""
    out = []
    for aset in xfile_core.read_file(path).animation_sets:
        times = np.concatenate([np.asarray(k.times) for a in aset.animations for k in a.keys])
        out.append((aset.name, int(times.min()), int(times.max())))
    return out


def clip_line(warnings: list[str]) -> list[str]:
    return [w for w in warnings if "on one timeline" in w]


def _actions_by_set() -> dict[str, list[tuple]]:
    """Set name -> every (object, action, slot) of the imported sample playing it (one action
    per ID before 4.4, one shared action from 4.4 on)."""
    out: dict[str, list[tuple]] = {}
    for ob in bpy.context.scene.objects:
        ad = ob.animation_data
        if ad is None:
            continue
        found = [(ad.action, getattr(ad, "action_slot", None))] if ad.action is not None else []
        found += [(st.action, getattr(st, "action_slot", None)) for tr in ad.nla_tracks for st in tr.strips
                  if st.action is not None]
        seen = set()
        for act, slot in found:
            name = act.name.split("|")[0]
            if name not in seen:
                seen.add(name)
                out.setdefault(name, []).append((ob, act, slot))
    return out


class _Only:
    """Make one set's actions the only thing playing on their objects; put everything back after."""

    def __init__(self, compat, entries: list[tuple]) -> None:
        self.compat, self.entries, self.saved = compat, entries, []

    def __enter__(self):
        for ob, act, slot in self.entries:
            ad = ob.animation_data
            self.saved.append((ob, ad.action, getattr(ad, "action_slot", None), ad.use_nla))
            ad.use_nla = False
            self.compat.assign_action(ob, act, slot)

    def __exit__(self, *exc):
        for ob, act, slot, use_nla in reversed(self.saved):
            self.compat.assign_action(ob, act, slot)
            ob.animation_data.use_nla = use_nla


def _exported(addon, folder: Path, stem: str) -> dict:
    """The current scene exported with and without the option, and Blender's points at the
    middle frame of each set (that set's actions alone playing)."""
    (folder / "irr").mkdir()
    on = folder / "irr" / f"{stem}.x"
    off = folder / "plain.x"
    result_on = export(addon, on, one_timeline=True)
    result_off = export(addon, off)
    ranges = set_ranges(on)
    acts = _actions_by_set()
    compat = mod(addon, "blender.compat")
    points, moved = {}, {}
    for name, first, last in ranges:
        start = min(act.frame_range[0] for _, act, _ in acts[name])
        mid = (first + last) // 2
        with _Only(compat, acts[name]):
            pts = blender_points(addon, {mid: start + (mid - first), first: start})
        points[name] = pts[mid]
        moved[name] = float(np.abs(pts[mid] - pts[first]).max())
    first_pts = next(iter(points.values()))
    size = float(np.linalg.norm(first_pts.max(axis=0) - first_pts.min(axis=0)))
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    return {"on": on, "off": off, "result_on": result_on, "result_off": result_off, "ranges": ranges,
            "points": points, "moved": moved, "size": size, "fps": fps, "actions": acts}


@pytest.fixture(scope="module")
def sample(addon, tmp_path_factory):
    """The bundled sample imported (Wave moves the arms, Bob the Hips and the head)."""
    assert SAMPLE.is_file(), f"{SAMPLE} is missing"
    bpy.ops.wm.read_homefile(use_empty=True)
    mod(addon, "importer").import_file(bpy.context, str(SAMPLE))
    bpy.context.view_layer.update()
    return _exported(addon, tmp_path_factory.mktemp("clips"), "sample")


@pytest.fixture(scope="module")
def rig(addon, tmp_path_factory):
    """test_interop's rig (action Walk, frames 1-24) and a second action Nod (frames 1-17, the
    hips held still, chest and head nodding), stashed in the NLA."""
    bpy.ops.wm.read_homefile(use_empty=True)
    rig_scene()
    ob = bpy.data.objects["Rig"]
    ad = ob.animation_data
    walk = (ad.action, getattr(ad, "action_slot", None))
    walk[0].name = "Walk"
    ad.action = None
    for pb in ob.pose.bones:
        pb.location, pb.rotation_quaternion = (0, 0, 0), (1, 0, 0, 0)
    # The hips keyed still: a channel an action does not key keeps whatever Blender last
    # evaluated (Walk's last lift while the exporter samples, rest here), which is no clip's.
    for path in ("location", "rotation_quaternion"):
        for frame in (1, 17):
            ob.pose.bones["Hips"].keyframe_insert(path, frame=frame)
    for frame, angle in ((1, 0.0), (9, 40.0), (17, -10.0)):
        for k, name in enumerate(("Chest", "Head")):
            pb = ob.pose.bones[name]
            euler = Euler((np.radians(angle * (1 + k)), 0, np.radians(angle / 2)))
            pb.rotation_quaternion = euler.to_quaternion()
            pb.keyframe_insert("rotation_quaternion", frame=frame)
    nod = (ad.action, getattr(ad, "action_slot", None))
    nod[0].name = "Nod"
    compat = mod(addon, "blender.compat")
    compat.assign_action(ob, *walk)
    compat.stash_in_nla(ob, *nod)
    bpy.context.scene.frame_set(1)
    return _exported(addon, tmp_path_factory.mktemp("clips_rig"), "rig")


def test_sets_have_consecutive_frame_ranges(sample):
    ranges = sample["ranges"]
    assert [r[0] for r in ranges] == ["Wave", "Bob"]
    assert ranges[0][1] == 0
    for (_, _, last), (_, first, _) in itertools.pairwise(ranges):
        assert first == last + 1  # starts one frame after the previous set ends: no overlap
    scene = xfile_core.read_file(sample["on"])
    assert scene.ticks_per_second == round(sample["fps"])  # frame numbers
    for (name, first, last) in ranges:
        a = min(act.frame_range[0] for _, act, _ in sample["actions"][name])
        b = max(act.frame_range[1] for _, act, _ in sample["actions"][name])
        assert last - first == round(b - a)  # each clip as long as its action, in frames
    # Every set keys the bones of its armature, the one it does not move held at its first
    # and last frame: Irrlicht would otherwise hold that joint's keys from the other set.
    targets = [{a.target for a in s.animations} for s in scene.animation_sets]
    assert targets[0] == targets[1] and {"ArmR", "Hips"} <= targets[0]


def test_sidecar_and_report_give_the_ranges(sample):
    ranges = sample["ranges"]
    doc = json.loads((sample["on"].parent / "sample.clips.json").read_text(encoding="utf-8"))
    assert doc == {"fps": round(sample["fps"]),
                   "clips": {name: {"x": first, "y": last} for name, first, last in ranges}}
    # The ranges are information, not a loss: an info line, never a warning.
    (line,) = clip_line(sample["result_on"].infos)
    assert clip_line(sample["result_on"].warnings) == []
    assert line.endswith(": " + ", ".join(f"{n} {a}-{b}" for n, a, b in ranges))
    assert f"at {round(sample['fps'])} fps" in line and line.startswith("2 animation sets")


def test_without_the_option_nothing_changes(sample):
    assert clip_line(sample["result_off"].warnings + sample["result_off"].infos) == []
    assert not (sample["off"].parent / "plain.clips.json").exists()
    ranges = set_ranges(sample["off"])
    assert [r[1] for r in ranges] == [0, 0]  # both sets from their own start, in ticks
    assert ranges[0][2] == 9600 and ranges[1][2] == 9600  # the sample's own ticks, as imported


def irrlicht_problems(case: dict, clips: list[str]) -> list[str]:
    """Irrlicht loads the file clean, its timeline covers every clip, and its vertices at the
    middle frame of each of ``clips`` are Blender's for that action (nearest points)."""
    clients.require_clients()
    path = case["on"]
    rec = clients.irrlicht(path.parent)[path.name]
    problems = [] if rec.get("clean") else [f"not clean: {rec.get('error')} {rec.get('loader_warnings')}"]
    ranges = case["ranges"]
    if rec.get("frame_count", -1) < ranges[-1][2]:
        problems.append(f"frame_count {rec.get('frame_count')} < {ranges[-1][2]}")
    mids = {name: (first + last) // 2 for name, first, last in ranges if name in clips}
    got = clients.irr_frames(path, sorted(mids.values()))
    size = case["size"]
    for name, mid in mids.items():
        want = case["points"][name]
        assert case["moved"][name] > 0.02 * size  # the clip really moves by its middle
        worst = max(nearest_distance(got[mid], want), nearest_distance(want, got[mid]))
        if worst > TOL * size:
            problems.append(f"{name} frame {mid}: {worst:.3g} > {TOL * size:.3g}")
    return problems


def test_irrlicht_plays_each_clip_of_a_blender_rig(rig):
    assert [r[0] for r in rig["ranges"]] == ["Walk", "Nod"]
    assert [r[1:] for r in rig["ranges"]] == [(1, 24), (25, 41)]
    assert irrlicht_problems(rig, ["Walk", "Nod"]) == []


def test_irrlicht_plays_the_samples_clips(sample):
    """Bob moves Hips, the frame above the weighted bones, which the importer makes a bone so
    that Blender's mesh follows it as every reader's does."""
    assert irrlicht_problems(sample, ["Wave", "Bob"]) == []


def test_blender_made_actions_start_after_each_other(addon, tmp_path):
    """Two actions made in Blender (frames 1-10 and 5-25, one stashed in the NLA): the first keeps
    its frames, the second follows it: 1-10, 11-31."""
    bpy.ops.wm.read_homefile(use_empty=True)
    ob = cube_object("Box")
    compat = mod(addon, "blender.compat")
    acts = []
    for name, (a, b) in (("Slide", (1, 10)), ("Lift", (5, 25))):
        ob.location = (0, 0, 0)
        ob.keyframe_insert("location", frame=a)
        ob.location = (1, 2, 3)
        ob.keyframe_insert("location", frame=b)
        act = ob.animation_data.action
        act.name = name
        acts.append((act, getattr(ob.animation_data, "action_slot", None)))
        ob.animation_data.action = None
    compat.assign_action(ob, *acts[0])
    compat.stash_in_nla(ob, acts[1][0], acts[1][1])
    path = tmp_path / "box.x"
    result = export(addon, path, one_timeline=True)
    assert set_ranges(path) == [("Slide", 1, 10), ("Lift", 11, 31)]
    doc = json.loads((tmp_path / "box.clips.json").read_text(encoding="utf-8"))
    assert doc["clips"] == {"Slide": {"x": 1, "y": 10}, "Lift": {"x": 11, "y": 31}}
    assert clip_line(result.infos)[0].endswith(": Slide 1-10, Lift 11-31")
    assert clip_line(result.warnings) == []


def test_targets_and_command_line(addon):
    targets = mod(addon, "exporter.targets")
    assert "one_timeline" in targets.CONTROLLED
    assert targets.options_for("IRRLICHT").one_timeline is True
    others = [t.key for t in targets.TARGETS if t.key != "IRRLICHT"]
    assert others and all(targets.options_for(key).one_timeline is False for key in others)
    cli = mod(addon, "cli.arguments")
    parse = cli.build_parser().parse_args
    assert cli.animation_options(parse(["a.blend", "--one-timeline"]))[1]["one_timeline"] is True
    assert cli.animation_options(parse(["a.blend", "--no-one-timeline"]))[1]["one_timeline"] is False
    assert "one_timeline" not in cli.animation_options(parse(["a.blend"]))[1]  # the target decides


def test_the_ranges_are_info_for_the_operator_and_x_convert(addon, tmp_path, capfd):
    """The operator reports the timeline line as INFO; x_convert keeps it in --report's record
    (``infos``) and prints it with --verbose, never as a warning."""
    bpy.ops.wm.read_homefile(use_empty=True)
    ob = cube_object("Box")
    ob.keyframe_insert("location", frame=1)
    ob.location = (1, 2, 3)
    ob.keyframe_insert("location", frame=10)
    capfd.readouterr()
    assert bpy.ops.export_scene.directx_x(filepath=str(tmp_path / "op.x"), one_timeline=True,
                                          time_base="FRAMES") == {'FINISHED'}
    out = capfd.readouterr()
    lines = [ln for ln in (out.out + out.err).splitlines() if "on one timeline" in ln]
    assert len(lines) == 1 and lines[0].startswith("Info: 1 animation set on one timeline")
    blend = tmp_path / "box.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    report = tmp_path / "r.json"
    assert addon.cli.main([str(blend), "--target", "IRRLICHT", "-o", str(tmp_path / "box.x"),
                           "--report", str(report), "--verbose"]) == 0
    err = capfd.readouterr().err
    (record,) = json.loads(report.read_text(encoding="utf-8"))["records"]
    assert clip_line(record["infos"]) and clip_line(record["warnings"]) == []
    assert f"info {blend}: 1 animation set on one timeline" in err
    assert "warning" not in err
