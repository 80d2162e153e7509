# SPDX-License-Identifier: GPL-3.0-or-later
"""The animation pass works on whole sets at once: each batched step gives what it gives for
one Animation (or one time) alone, so batching changes nothing in what is imported."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from xfile_core.model import Animation, AnimationKey


@pytest.fixture
def anim(addon):
    return importlib.import_module(addon.__name__ + ".importer.animation")


def _animation(rng, kinds: tuple[int, ...], n: int, target: str = "F") -> Animation:
    keys = []
    for kind in kinds:
        times = np.sort(rng.choice(np.arange(0, 4000, 160), n, replace=False)).astype(np.int64)
        if kind == 1:
            values = rng.normal(size=(n, 3)) * 0.2 + 1.0
        elif kind == 0:
            values = rng.normal(size=(n, 4))
            values[n // 2] = 0.0  # a zero quaternion: read as no rotation, with a note
        elif kind == 2:
            values = rng.normal(size=(n, 3))
        else:
            rot = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0] * rng.uniform(0.5, 2, (n, 1, 1))
            m = np.zeros((n, 4, 4))
            m[:, :3, :3], m[:, 3, :3], m[:, 3, 3] = rot, rng.normal(size=(n, 3)), 1.0
            values = m.reshape(n, 16)
        keys.append(AnimationKey(key_type=kind, times=times, values=values))
    return Animation(target=target, keys=keys)


def test_key_tracks_of_a_set_are_each_animation_s_own(anim):
    rng = np.random.default_rng(5)
    anims = [_animation(rng, kinds, n) for kinds, n in
             [((0, 1, 2), 7), ((4,), 9), ((0,), 3), ((4, 0), 5), ((2,), 1), ((4,), 2)]]
    together = anim._key_tracks_all(anims)
    for a, (by_type, notes) in zip(anims, together, strict=True):
        alone, alone_notes = anim._key_tracks_all([a])[0]
        assert notes == alone_notes
        assert sorted(by_type) == sorted(alone)
        for kt in by_type:
            assert np.array_equal(by_type[kt][0], alone[kt][0])
            assert np.array_equal(by_type[kt][1], alone[kt][1])
    # The notes say what was found, per Animation.
    assert together[0][1] == ["1 rotation keys are zero quaternions; read as no rotation"]
    assert together[3][1][0] == "an Animation mixes matrix keys with other keys; the matrix keys win"
    assert sorted(together[1][0]) == [0, 1, 2]  # matrix keys split into rotation, scale, position


def test_rigid_arcs_of_a_batch_are_each_member_s_own(anim):
    rng = np.random.default_rng(7)
    m = 6
    lefts = np.repeat(np.eye(4)[None], m, axis=0)
    lefts[1, :3, :3] = np.diag([1.0, 2.0, 1.0])  # not a similarity: probed
    lefts[2, :3, :3] *= 3.0  # a uniform scale: still rigid, a smaller arc per piece
    rights = np.repeat(np.eye(4)[None], m, axis=0)
    rights[3, :3, 3] = [0.5, 0.0, 0.0]  # a translation after the motion: probed
    tracks = [{1: (np.arange(4.0), np.ones((4, 3)) * s)} for s in (1.0, 1.0, 1.0, 1.0, 2.0, 1.0)]
    tracks[5] = {1: (np.arange(4.0), rng.uniform(0.5, 2.0, (4, 3)))}  # neither constant nor uniform
    rep = tracks[0]
    together = anim.arcs_decide(lefts, rights, rep, tracks, 2.0, 4e-4)
    alone = [anim.arcs_decide(lefts[r:r + 1], rights[r:r + 1], rep, tracks[r:r + 1], 2.0, 4e-4)[0]
             for r in range(m)]
    assert together == alone
    assert [a is None for a in together] == [False, True, False, True, False, True]
    assert together[2] < together[0] and together[4] < together[0]


def test_keys_added_between_keys_reuse_the_bases_at_known_times(anim):
    rng = np.random.default_rng(11)
    calls: list[int] = []
    axis = rng.normal(size=(3, 3))

    def basis_at(t):
        calls.append(len(t))
        angle = t[None, :, None] * np.array([1.0, 0.5, 0.25])[:, None, None] * 1e-3
        out = np.zeros((3, len(t), 4, 4))
        c, s = np.cos(angle[..., 0]), np.sin(angle[..., 0])
        out[:, :, 0, 0], out[:, :, 0, 1], out[:, :, 1, 0], out[:, :, 1, 1] = c, -s, s, c
        out[:, :, 2, 2] = out[:, :, 3, 3] = 1.0
        out[:, :, :3, 3] = axis[:, None, :] * t[None, :, None] * 1e-3
        return out

    sampled = anim._Sampled(basis_at)
    coarse = np.array([0.0, 400.0, 800.0])
    fine = np.array([0.0, 100.0, 200.0, 400.0, 600.0, 800.0])
    sampled.at(coarse)
    loc, quat, scale = sampled.at(fine)
    assert calls == [3, 3]  # the second call evaluated the three new times only
    direct = anim._Sampled(basis_at).at(fine)
    for got, want in zip((loc, quat, scale), direct, strict=True):
        assert np.array_equal(got, want)
