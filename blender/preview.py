# SPDX-License-Identifier: GPL-3.0-or-later
"""Headless preview renders: framing, a Cycles CPU render, and an ID's custom preview.

One framing for the demo (``samples/main_job.py``) and the asset library: the square
resolution is set first (``camera_fit_coords`` fits the scene's aspect, 1920x1080 in an
empty file), then the camera is fitted to the evaluated (posed, deformed) vertices in world
space, not to bounding-box corners (a thin model seen from a corner would fill a third of the
picture), with a margin, and its clip range set around the model (the default 0.1..100 cuts
away models of 800 units or 0.004).

Only Cycles on the CPU renders without a GPU context: Workbench, EEVEE and
``asset_generate_preview`` abort the process where there is no EGL, with no exception to
catch. 8 samples without a denoiser (which costs about 2 s a render on 2 cores) are enough
at 256 pixels. Render results cannot be read from Python, so the render is written to a
temporary PNG and read back; its pixels are display values with straight alpha, bottom row
first, which is what an ID preview holds.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Iterable

import bpy
import numpy as np
from mathutils import Vector

from ..common import axes

SIZE = 256
SAMPLES = 8
MARGIN = 0.15  # of the camera's distance, added around the fitted model
VIEW = (1.1, 0.0, 0.8)  # the camera's rotation (radians): from the front right, a little above
MAX_POINTS = 100_000  # vertices handed to camera_fit_coords (the extremes always among them)
ICON_SIZE = 32
_MADE = "io_scene_x preview"  # name of the camera, light and world a render adds and removes


def evaluated_points(objects: Iterable[bpy.types.Object], depsgraph) -> np.ndarray:
    """World positions (N, 3) of the evaluated vertices of the mesh objects among ``objects``:
    as the armature deforms them at the current frame. Large meshes are thinned out, each mesh's
    extreme vertices along every axis kept."""
    out = []
    for ob in objects:
        if ob.type != "MESH":
            continue
        ev = ob.evaluated_get(depsgraph)
        me = ev.data
        n = len(me.vertices)
        if not n:
            continue
        co = np.empty(n * 3, np.float32)
        me.vertices.foreach_get("co", co)
        m = np.array(ev.matrix_world, np.float64)
        out.append(axes.apply_linear(co.reshape(n, 3).astype(np.float64), m[:3, :3]) + m[:3, 3])
    if not out:
        return np.empty((0, 3), np.float64)
    pts = np.concatenate(out)
    if len(pts) > MAX_POINTS:
        extremes = np.concatenate([pts.argmin(axis=0), pts.argmax(axis=0)])
        pts = np.concatenate([pts[:: len(pts) // MAX_POINTS + 1], pts[extremes]])
    return pts


def frame_camera(scene, camera: bpy.types.Object, points: np.ndarray, size: int,
                 margin: float = MARGIN) -> None:
    """Point ``camera`` (rotated to ``VIEW``) at ``points`` so they fill a ``size`` square render."""
    r = scene.render
    r.resolution_x = r.resolution_y = size  # before fitting: it fits the scene's aspect
    r.resolution_percentage = 100
    camera.rotation_euler = VIEW
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    location, _ = camera.camera_fit_coords(depsgraph, points.astype(np.float32).ravel())
    lo, hi = points.min(axis=0), points.max(axis=0)
    center = Vector(((lo + hi) / 2).tolist())
    radius = float(np.linalg.norm(hi - lo)) / 2
    camera.location = location + (location - center) * margin
    distance = (camera.location - center).length
    end = 1.1 * (distance + radius) + 1e-3
    camera.data.clip_end = end
    # As far as is safe for depth precision, never past the nearest point of the model.
    camera.data.clip_start = max(0.5 * (distance - radius), end * 1e-5)


def preview_frame(objects: Iterable[bpy.types.Object]) -> int | None:
    """The middle frame of the first animation the objects play (the lowest set index, an
    armature's first), or None when none plays."""
    from ..common import contract

    playing = []
    for ob in objects:
        ad = ob.animation_data
        if ad is not None and ad.action is not None:
            index = ad.action.get(contract.SET_INDEX, 1 << 30)
            playing.append((index, ob.type != "ARMATURE", ob.name, ad.action))
    if not playing:
        return None
    action = min(playing, key=lambda p: p[:3])[3]
    start, end = action.frame_range
    return round((start + end) / 2)


def _settings(scene, samples: int, transparent: bool) -> None:
    r = scene.render
    r.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 4
    r.film_transparent = transparent
    scene.view_settings.view_transform = "Standard"  # AgX and Filmic wash out flat colours
    r.image_settings.file_format = "PNG"
    r.image_settings.color_mode = "RGBA"
    r.image_settings.color_depth = "8"


def render_png(scene, objects: list[bpy.types.Object], path: str | os.PathLike, size: int = SIZE,
               samples: int = SAMPLES, transparent: bool = True) -> float:
    """Render ``objects`` (as they are at the current frame) framed in a ``size`` square PNG at
    ``path``; the seconds the render took. RuntimeError when there is no mesh to frame.

    A camera, a sun and (if the scene has none) a world are added for the render and removed
    afterwards, with the Render Result image, so a file saved later holds only what it held before."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    points = evaluated_points(objects, depsgraph)
    if not len(points):
        raise RuntimeError("nothing to render: no mesh with vertices")
    cam = bpy.data.objects.new(_MADE, bpy.data.cameras.new(_MADE))
    sun = bpy.data.objects.new(_MADE, bpy.data.lights.new(_MADE, "SUN"))
    made_world = scene.world is None
    old_camera = scene.camera
    results = {img.as_pointer() for img in bpy.data.images if img.type == "RENDER_RESULT"}
    try:
        for ob in (cam, sun):
            scene.collection.objects.link(ob)
        scene.camera = cam
        sun.data.energy = 3.0
        sun.rotation_euler = (0.6, 0.2, 0.9)
        if made_world:
            scene.world = bpy.data.worlds.new(_MADE)
            scene.world.color = (0.25, 0.25, 0.28)
        frame_camera(scene, cam, points, size)
        _settings(scene, samples, transparent)
        scene.render.filepath = os.fspath(path)
        start = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        return time.perf_counter() - start
    finally:
        scene.camera = old_camera
        for ob in (cam, sun):
            data = ob.data
            bpy.data.objects.remove(ob)
            (bpy.data.cameras if data.id_type == "CAMERA" else bpy.data.lights).remove(data)
        if made_world and scene.world is not None:
            world, scene.world = scene.world, None
            bpy.data.worlds.remove(world)
        made = [i for i in bpy.data.images if i.type == "RENDER_RESULT" and i.as_pointer() not in results]
        for img in made:
            bpy.data.images.remove(img)  # the render's result: not for the saved file


def read_png_pixels(path: str | os.PathLike) -> np.ndarray:
    """An 8-bit PNG's pixels as (H, W, 4) float (byte / 255, straight alpha), bottom row first."""
    img = bpy.data.images.load(os.fspath(path))
    try:
        w, h = img.size
        px = np.empty(w * h * 4, np.float32)
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    return px.reshape(h, w, 4)


def render_pixels(scene, objects: list[bpy.types.Object], size: int = SIZE,
                  samples: int = SAMPLES) -> tuple[np.ndarray, float]:
    """(pixels, seconds): ``objects`` rendered on a transparent background (see :func:`render_png`)."""
    folder = tempfile.mkdtemp(prefix="io_scene_x-preview-")
    try:
        png = os.path.join(folder, "preview.png")
        seconds = render_png(scene, objects, png, size, samples)
        return read_png_pixels(png), seconds
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def set_preview(idb: bpy.types.ID, pixels: np.ndarray) -> None:
    """Make ``pixels`` ((H, W, 4) float, bottom row first) the ID's custom preview, saved with
    the file: the image the Asset Browser shows, and a 32-pixel icon for lists."""
    prv = idb.preview_ensure()
    h, w = pixels.shape[:2]
    prv.image_size = (w, h)
    prv.image_pixels_float.foreach_set(np.ascontiguousarray(pixels, np.float32).ravel())
    iy, ix = np.arange(ICON_SIZE) * h // ICON_SIZE, np.arange(ICON_SIZE) * w // ICON_SIZE
    prv.icon_size = (ICON_SIZE, ICON_SIZE)
    prv.icon_pixels_float.foreach_set(np.ascontiguousarray(pixels[iy][:, ix], np.float32).ravel())


def preview_pixels(idb: bpy.types.ID) -> np.ndarray | None:
    """The ID's preview image as (H, W, 4) float, bottom row first; None when it has none."""
    prv = idb.preview
    if prv is None or not prv.image_size[0] or not prv.image_size[1]:
        return None
    w, h = prv.image_size
    px = np.empty(w * h * 4, np.float32)
    prv.image_pixels_float.foreach_get(px)
    return px.reshape(h, w, 4)
