# SPDX-License-Identifier: GPL-3.0-or-later
"""anim_math: the transform math the importer and the exporter share (no bpy)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from io_scene_x.common import anim_math as am

finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
quats = arrays(np.float64, 4, elements=finite).filter(lambda q: np.linalg.norm(q) > 0.1)
scales = arrays(np.float64, 3, elements=st.floats(0.05, 20.0)).map(lambda s: s)
signs = arrays(np.float64, 3, elements=st.sampled_from([-1.0, 1.0]))
moves = arrays(np.float64, 3, elements=st.floats(-100.0, 100.0))


def rodrigues(axis, angle):
    """Column-vector rotation about a unit axis, written independently of anim_math."""
    x, y, z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def test_quat_matrix_is_hamilton_column_vector():
    # 90 degrees about +Z takes +X to +Y (column vectors): q = (cos 45, 0, 0, sin 45).
    q = np.array([[math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)]])
    np.testing.assert_allclose(am.quat_to_matrix(q)[0] @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(am.quat_to_matrix(q)[0], rodrigues([0, 0, 1], math.pi / 2), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(quats)
def test_quaternion_matrix_quaternion_up_to_sign(q):
    q = q / np.linalg.norm(q)
    back = am.matrix_to_quat(am.quat_to_matrix(q[None]))[0]
    assert abs(abs(np.dot(back, q)) - 1.0) < 1e-9
    np.testing.assert_allclose(np.linalg.norm(back), 1.0, atol=1e-12)


def test_matrix_to_quat_prefers_positive_w_on_ties():
    # A quarter turn about X ties 4w² with 4x²: w wins, so the quaternion is (c, s, 0, 0).
    q = am.matrix_to_quat(rodrigues([1, 0, 0], math.pi / 2)[None])[0]
    np.testing.assert_allclose(q, [math.sqrt(0.5), math.sqrt(0.5), 0, 0], atol=1e-12)
    np.testing.assert_allclose(am.matrix_to_quat(np.eye(3)[None])[0], [1, 0, 0, 0])
    # Half turns: w = 0, the axis component positive.
    np.testing.assert_allclose(
        am.matrix_to_quat(rodrigues([0, 1, 0], math.pi)[None])[0], [0, 0, 1, 0], atol=1e-12
    )


def test_matrix_to_quat_stays_finite_off_orthonormal():
    # Slightly non-orthonormal (float32 data): clamped square roots, a unit answer.
    m = rodrigues([1, 2, 3], 3.1)[None] * (1 + 1e-6)
    q = am.matrix_to_quat(m)
    assert np.isfinite(q).all()
    np.testing.assert_allclose(np.linalg.norm(q), 1.0)


@settings(max_examples=200, deadline=None)
@given(quats, scales, signs, moves)
def test_rows_srt_round_trip(q, s, sign, t):
    s = s * sign
    m = am.compose_rows(s[None], q[None], t[None])
    s2, q2, t2 = am.decompose_rows(m)
    np.testing.assert_allclose(am.compose_rows(s2, q2, t2), m, atol=1e-9 * max(1.0, np.abs(m).max()))
    np.testing.assert_allclose(t2[0], t)
    np.testing.assert_allclose(np.abs(s2[0]), np.abs(s), rtol=1e-9)
    # A mirror is one negative scale, on the first axis; R stays a rotation.
    assert (s2[0, 1:] > 0).all()
    assert (s2[0, 0] < 0) == (np.prod(sign) < 0)
    r = am.quat_to_matrix(q2)[0]
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(quats, scales, moves, st.lists(st.integers(0, 2), min_size=1, max_size=3, unique=True))
def test_zero_scale_axes(q, s, t, zeros):
    s = s.copy()
    s[zeros] = 0.0
    m = am.compose_rows(s[None], q[None], t[None])
    s2, q2, t2 = am.decompose_rows(m)
    assert np.isfinite(s2).all() and np.isfinite(q2).all()
    np.testing.assert_allclose(s2[0, zeros], 0.0)
    np.testing.assert_allclose(np.linalg.norm(q2[0]), 1.0, atol=1e-12)
    np.testing.assert_allclose(am.compose_rows(s2, q2, t2), m, atol=1e-9 * max(1.0, np.abs(m).max()))


def test_zero_scale_keeps_the_other_axes_rotation():
    # Row 1 zero: rows 0 and 2 keep their directions; the made-up axis completes a rotation.
    r = rodrigues([0, 0, 1], 0.5)
    a = r * np.array([2.0, 0.0, 3.0])[:, None]
    s, rot = am.split_rows(a[None])
    np.testing.assert_allclose(s[0], [2.0, 0.0, 3.0])
    np.testing.assert_allclose(rot[0], r, atol=1e-12)
    # All zero: identity rotation, zero scale (not NaN, not a scale of 1).
    s, rot = am.split_rows(np.zeros((1, 3, 3)))
    np.testing.assert_allclose(s[0], 0.0)
    np.testing.assert_allclose(rot[0], np.eye(3))


def test_columns_split_is_the_transpose_of_rows():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(5, 4))
    s = rng.uniform(0.2, 3, size=(5, 3)) * [[-1, 1, 1]]
    t = rng.normal(size=(5, 3))
    cols = np.swapaxes(am.compose_rows(s, q, t), 1, 2)  # T · R · S, column vectors
    loc, q2, s2 = am.split_columns(cols)
    np.testing.assert_allclose(loc, t)
    np.testing.assert_allclose(s2, s, rtol=1e-9)
    # Rows R as written are the column-vector matrix of q; transposed, they are its conjugate's.
    conj = q * [1, -1, -1, -1] / np.linalg.norm(q, axis=1)[:, None]
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", q2, conj)), 1.0, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(st.lists(quats, min_size=2, max_size=30), st.lists(st.booleans(), min_size=30, max_size=30))
def test_continuity_flips_to_the_short_way(qs, flips):
    q = np.array(qs) / np.linalg.norm(qs, axis=1, keepdims=True)
    q[np.array(flips[: len(q)])] *= -1
    c = am.make_continuous(q)
    assert (np.einsum("ij,ij->i", c[1:], c[:-1]) >= 0).all()
    np.testing.assert_allclose(c[0], q[0])  # the first key keeps its sign
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", c, q)), 1.0, atol=1e-12)  # same rotations


def test_continuity_restarts_at_track_starts():
    # Two tracks stacked: no comparison across the boundary, each continuous inside.
    a = np.array([[1.0, 0, 0, 0], [-1.0, 0, 0, 0], [-1.0, 0, 0, 0]])
    np.testing.assert_allclose(am.make_continuous(a)[:, 0], [1, 1, 1])
    c = am.make_continuous(a, starts=np.array([0, 2]))
    np.testing.assert_allclose(c[:, 0], [1, 1, 1])  # track 2 carries track 1's flip: still one rotation
    b = np.array([[1.0, 0, 0, 0], [-1.0, 0, 0, 0]])
    np.testing.assert_allclose(am.make_continuous(b, starts=np.array([0, 1]))[:, 0], [1, -1])


def test_slerp_ends_middle_and_short_arc():
    a = np.array([1.0, 0, 0, 0])
    b = np.array([math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])  # 90 degrees about Z
    out = am.slerp(np.stack([a, a, a]), np.stack([b, b, -b]), np.array([0.0, 0.5, 0.5]))
    np.testing.assert_allclose(out[0], a, atol=1e-12)
    half = [math.cos(math.pi / 8), 0, 0, math.sin(math.pi / 8)]
    np.testing.assert_allclose(out[1], half, atol=1e-12)
    np.testing.assert_allclose(out[2], half, atol=1e-12)  # -b is the same rotation: short way


@settings(max_examples=100, deadline=None)
@given(quats, scales, moves)
def test_affine_inverse(q, s, t):
    m = np.swapaxes(am.compose_rows(s[None], q[None], t[None]), 1, 2)
    np.testing.assert_allclose(am.affine_inverse(m)[0] @ m[0], np.eye(4), atol=1e-9)


def test_euler_orders_and_axis_angle():
    e = np.array([[0.3, -0.7, 1.1]])
    rx, ry, rz = (rodrigues(ax, a) for ax, a in zip(np.eye(3), e[0], strict=True))
    np.testing.assert_allclose(am.euler_matrix(e, "XYZ")[0], rz @ ry @ rx, atol=1e-12)  # X applied first
    np.testing.assert_allclose(am.euler_matrix(e, "ZXY")[0], ry @ rx @ rz, atol=1e-12)
    aa = np.array([[1.2, 0.0, 0.0, 2.0], [0.5, 0.0, 0.0, 0.0]])
    got = am.axis_angle_matrix(aa)
    np.testing.assert_allclose(got[0], rodrigues([0, 0, 1], 1.2), atol=1e-12)
    np.testing.assert_allclose(got[1], np.eye(3))  # a zero axis is no rotation


def test_blender_zero_quaternion_is_a_half_turn_about_x():
    # Blender's normalize_qt makes a zero quaternion (0, 1, 0, 0), not the identity.
    got = am.blender_quat_matrix(np.array([[0.0, 0, 0, 0], [2.0, 0, 0, 0]]))
    np.testing.assert_allclose(got[0], np.diag([1.0, -1.0, -1.0]), atol=1e-12)
    np.testing.assert_allclose(got[1], np.eye(3))


def test_pose_chain_matches_hand_composition():
    rest = np.array([np.eye(4), np.eye(4)])
    rest[1][:3, 3] = [0, 1, 0]  # the child's head at the parent's tail
    basis = np.zeros((2, 1, 4, 4))
    basis[0, 0] = np.eye(4)
    basis[0, 0][:3, :3] = rodrigues([0, 0, 1], math.pi / 2)
    basis[1, 0] = np.eye(4)
    basis[1, 0][:3, 3] = [0, 0.5, 0]
    pose = am.pose_chain(rest, [-1, 0], basis)
    np.testing.assert_allclose(pose[0, 0], basis[0, 0])
    # child: parent pose · (rest0⁻¹ · rest1) · basis1: its head goes to (-1.5, 0, 0).
    np.testing.assert_allclose(pose[1, 0][:3, 3], [-1.5, 0, 0], atol=1e-12)


def test_trs_columns():
    turn = rodrigues([0, 0, 1], math.pi / 2)[None]
    m = am.trs_columns(np.array([[1.0, 2, 3]]), turn, np.array([[2.0, 1, 1]]))
    np.testing.assert_allclose(m[0] @ [1, 0, 0, 1], [1, 4, 3, 1], atol=1e-12)  # scaled, turned, moved


def test_has_shear_tells_a_sheared_local_from_scale_rotation_translation():
    rot = am.quat_to_matrix(np.array([[math.cos(0.35), 0, 0, math.sin(0.35)]]))[0]
    srt = np.eye(4)
    srt[:3, :3] = np.diag([2.0, 0.5, 1.0]) @ rot  # row vectors: scale first, then rotate
    srt[3, :3] = (1, 2, 3)
    assert not am.has_shear(srt[None])
    mirrored = srt.copy()
    mirrored[0, :3] *= -1
    assert not am.has_shear(mirrored[None])
    flat = srt.copy()
    flat[1, :3] = 0  # a zero scale axis is no shear
    assert not am.has_shear(flat[None])
    # Inherit Scale None under a parent scaled (2, 0.5, 1): rotate first, then undo the scale.
    sheared = srt.copy()
    sheared[:3, :3] = rot @ np.diag([0.5, 2.0, 1.0])
    assert am.has_shear(np.stack([srt, sheared]))
    noisy = srt.copy()
    noisy[:3, :3] += 1e-7  # float32 sampling noise
    assert not am.has_shear(noisy[None])
