# SPDX-License-Identifier: GPL-3.0-or-later
"""Transform math shared by the importer and the exporter (no bpy: numpy only).

Conventions: quaternions are (w, x, y, z), Hamilton; a quaternion's matrix is the
column-vector rotation matrix (Blender's), which is also the file's row-vector matrix as
written (docs/format.md#rotation-keys). Row-vector file matrices are ``Local = S · R · T``.
"""

from __future__ import annotations

import numpy as np

# Below this a row (or column) length counts as a zero scale axis.
ZERO_SCALE = 1e-12


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # np.cross costs ~50 us of Python per call on small arrays; this is plain array arithmetic.
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def det3(a: np.ndarray) -> np.ndarray:
    """Determinants of (..., 3, 3) matrices."""
    return np.einsum("...i,...i->...", a[..., 0, :], _cross(a[..., 1, :], a[..., 2, :]))


def affine_inverse(m: np.ndarray) -> np.ndarray:
    """Inverse of affine column-vector 4x4 matrices (..., 4, 4) whose last row is 0, 0, 0, 1.

    numpy's LAPACK inverse costs 0.1-0.3 ms per 4x4 call on a busy machine (thread start-up),
    which added 0.6 s to a 64-bone import; cross products do not."""
    a = m[..., :3, :3]
    r0, r1, r2 = a[..., 0, :], a[..., 1, :], a[..., 2, :]
    adj = np.stack([_cross(r1, r2), _cross(r2, r0), _cross(r0, r1)], axis=-1)
    inv_a = adj / det3(a)[..., None, None]
    out = np.zeros(m.shape)
    out[..., :3, :3] = inv_a
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", inv_a, m[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of quaternions (n, 4) (w, x, y, z), normalized first."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    m = np.empty((len(q), 3, 3))
    m[:, 0, 0] = 1 - 2 * (y * y + z * z)
    m[:, 0, 1] = 2 * (x * y - w * z)
    m[:, 0, 2] = 2 * (x * z + w * y)
    m[:, 1, 0] = 2 * (x * y + w * z)
    m[:, 1, 1] = 1 - 2 * (x * x + z * z)
    m[:, 1, 2] = 2 * (y * z - w * x)
    m[:, 2, 0] = 2 * (x * z - w * y)
    m[:, 2, 1] = 2 * (y * z + w * x)
    m[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) of rotation matrices (n, 3, 3) (column-vector convention).

    Shepperd's method: divide by the largest of 4w², 4x², 4y², 4z² (w on a tie, so the
    identity and quarter turns come out with w > 0); sqrt arguments are clamped, so a
    not-quite-orthonormal matrix gives a finite answer."""
    m = np.asarray(m, dtype=np.float64)
    n = len(m)
    q = np.empty((n, 4))
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    case = np.argmax(np.stack([tr, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1), axis=1) - 1
    s = case == -1
    if s.any():
        r = np.sqrt(np.maximum(1.0 + tr[s], 1e-300)) * 2
        q[s, 0] = 0.25 * r
        q[s, 1] = (m[s, 2, 1] - m[s, 1, 2]) / r
        q[s, 2] = (m[s, 0, 2] - m[s, 2, 0]) / r
        q[s, 3] = (m[s, 1, 0] - m[s, 0, 1]) / r
    for i in range(3):
        s = case == i
        if not s.any():
            continue
        j, k = (i + 1) % 3, (i + 2) % 3
        r = np.sqrt(np.maximum(1.0 + m[s, i, i] - m[s, j, j] - m[s, k, k], 1e-300)) * 2
        q[s, 0] = (m[s, k, j] - m[s, j, k]) / r
        q[s, 1 + i] = 0.25 * r
        q[s, 1 + j] = (m[s, j, i] + m[s, i, j]) / r
        q[s, 1 + k] = (m[s, k, i] + m[s, i, k]) / r
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def make_continuous(q: np.ndarray, starts: np.ndarray | None = None) -> np.ndarray:
    """Flip quaternion signs so consecutive keys never take the long way round (q and -q are
    the same rotation; slerp and Blender's linear quaternion F-curves need neighbours on the
    same side). ``starts`` marks where independent tracks begin in a stacked array."""
    if len(q) < 2:
        return q
    step = np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0, -1.0, 1.0)
    if starts is not None:
        starts = np.asarray(starts)
        step[starts[starts > 0] - 1] = 1.0
    flips = np.concatenate([[1.0], np.cumprod(step)])
    return q * flips[:, None]


def slerp(a: np.ndarray, b: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Shortest-arc spherical interpolation of unit quaternions (..., 4) by fractions f (...)."""
    d = np.einsum("...i,...i->...", a, b)
    b = np.where((d < 0)[..., None], -b, b)
    theta = np.arccos(np.clip(np.abs(d), -1, 1))
    small = theta < 1e-6
    st = np.where(small, 1.0, np.sin(theta))
    wa = np.where(small, 1 - f, np.sin((1 - f) * theta) / st)
    wb = np.where(small, f, np.sin(f * theta) / st)
    out = a * wa[..., None] + b * wb[..., None]
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def split_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(scales (n, 3), rotations (n, 3, 3)) with ``a == scales[:, :, None] * rotations`` for
    (n, 3, 3) blocks whose rows are the scaled axes (shear is not represented).

    A zero-length row is a zero scale: its axis of R is made up (orthonormal, det +1) so R
    stays a rotation and S · R still gives the zero row. A mirror goes into the scale, on
    the first axis only (R stays a rotation)."""
    a = np.asarray(a, dtype=np.float64)
    s = np.linalg.norm(a, axis=2)
    zero = ~(s > ZERO_SCALE)  # NaN counts as zero too
    r = a / np.where(zero, 1.0, s)[:, :, None]
    s = np.where(zero, 0.0, s)
    r[zero] = 0.0
    nz = zero.sum(axis=1)
    one = np.flatnonzero(nz == 1)
    if len(one):  # the missing axis completes the other two, in cyclic order (det > 0)
        i = np.argmax(zero[one], axis=1)
        j, k = (i + 1) % 3, (i + 2) % 3
        c = _cross(r[one, j], r[one, k])
        norm = np.linalg.norm(c, axis=1)
        ok = norm > ZERO_SCALE
        r[one, i] = c / np.where(ok, norm, 1.0)[:, None]
        # The other two are parallel (rank one, not S · R anyway): rebuilt from the first below.
        zero[one[~ok], k[~ok]] = True
        nz = zero.sum(axis=1)
    two = np.flatnonzero(nz == 2)
    if len(two):  # one axis kept: two made-up perpendicular axes after it, cyclically
        i = np.argmax(~zero[two], axis=1)
        keep = r[two, i]
        b = _perpendicular(keep)
        r[two, (i + 1) % 3] = b
        r[two, (i + 2) % 3] = _cross(keep, b)
    r[nz == 3] = np.eye(3)
    mirror = det3(r) < 0
    s[mirror, 0] *= -1
    r[mirror, 0] *= -1
    return s, r


def _perpendicular(v: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit vector of (n, 3)."""
    axis = np.eye(3)[np.argmin(np.abs(v), axis=1)]
    p = _cross(v, axis)
    return p / np.linalg.norm(p, axis=1, keepdims=True)


def decompose_rows(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row-vector 4x4s (n, 4, 4) = S · R · T as scales (n, 3), quaternions (n, 4), translations (n, 3)."""
    m = np.asarray(m, dtype=np.float64)
    s, r = split_rows(m[:, :3, :3])
    # R as written in the file (row vectors) is the Hamilton matrix of q (docs/format.md#rotation-keys).
    return s, matrix_to_quat(r), m[:, 3, :3].copy()


def compose_rows(s: np.ndarray, q: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Row-vector 4x4s (n, 4, 4) = S · R · T from scales (n, 3), quaternions (n, 4), translations (n, 3)."""
    out = np.zeros((len(q), 4, 4))
    out[:, :3, :3] = np.asarray(s, dtype=np.float64)[:, :, None] * quat_to_matrix(q)
    out[:, 3, :3] = t
    out[:, 3, 3] = 1.0
    return out


def has_shear(m: np.ndarray, rtol: float = 1e-5) -> bool:
    """Whether any of the (n, 4, 4) row-vector matrices is not a scale · rotation · translation
    (:func:`compose_rows` of its :func:`decompose_rows` differs), beyond ``rtol`` of its largest
    scale: the float noise of sampled matrices is not shear."""
    m = np.asarray(m, dtype=np.float64)
    s, q, t = decompose_rows(m)
    back = compose_rows(s, q, t)
    big = np.maximum(np.abs(s).max(axis=1), 1e-30)
    return bool((np.abs(back[:, :3, :3] - m[:, :3, :3]).max(axis=(1, 2)) > rtol * big).any())


def split_columns(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Column-vector 4x4s (n, 4, 4) = T · R · S as locations (n, 3), quaternions (n, 4), scales (n, 3)."""
    m = np.asarray(m, dtype=np.float64)
    s, r = split_rows(np.swapaxes(m[:, :3, :3], 1, 2))
    return m[:, :3, 3].copy(), matrix_to_quat(np.swapaxes(r, 1, 2)), s


# --- Blender's transform channels (column vectors), as BKE_pchan_to_mat4 / BKE_object_to_mat4 compose them


def blender_quat_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of quaternion channels (n, 4), normalized as Blender does:
    a zero quaternion is read as (0, 1, 0, 0) (``normalize_qt``), not as no rotation."""
    q = np.array(q, dtype=np.float64)
    zero = ~(np.linalg.norm(q, axis=1) > 0)
    q[zero] = (0.0, 1.0, 0.0, 0.0)
    return quat_to_matrix(q)


def _axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros((len(angle), 3, 3))
    j, k = (axis + 1) % 3, (axis + 2) % 3
    m[:, axis, axis] = 1.0
    m[:, j, j] = c
    m[:, k, k] = c
    m[:, k, j] = s
    m[:, j, k] = -s
    return m


def euler_matrix(e: np.ndarray, order: str) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of Euler angles (n, 3) in radians; ``order`` like "XYZ"
    names the axis applied first first (Blender's rotation modes)."""
    e = np.asarray(e, dtype=np.float64)
    m = np.broadcast_to(np.eye(3), (len(e), 3, 3))
    for letter in order:
        axis = "XYZ".index(letter)
        m = _axis_rotation(axis, e[:, axis]) @ m
    return m


def axis_angle_matrix(aa: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of (angle, x, y, z) channels; a zero axis is no rotation."""
    aa = np.asarray(aa, dtype=np.float64)
    axis = aa[:, 1:]
    norm = np.linalg.norm(axis, axis=1)
    ok = norm > 0
    half = np.where(ok, aa[:, 0], 0.0) * 0.5
    u = axis / np.where(ok, norm, 1.0)[:, None]
    q = np.concatenate([np.cos(half)[:, None], np.sin(half)[:, None] * u], axis=1)
    return quat_to_matrix(q)


def trs_columns(loc: np.ndarray, rot: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Column-vector 4x4s (n, 4, 4) = T · R · S from locations, (n, 3, 3) rotations and scales."""
    out = np.zeros((len(rot), 4, 4))
    out[:, :3, :3] = rot * np.asarray(scale, dtype=np.float64)[:, None, :]
    out[:, :3, 3] = loc
    out[:, 3, 3] = 1.0
    return out


def pose_chain(rest: np.ndarray, parents: list[int], basis: np.ndarray) -> np.ndarray:
    """Posed bones in armature space (b, n, 4, 4) for bones with the default inheritance
    (full rotation and scale, local location), as Blender's ``BKE_pose_where_is_bone``:
    ``Pose = ParentPose · ParentRest⁻¹ · Rest · Basis`` (a root bone: ``Rest · Basis``).

    ``rest`` (b, 4, 4): ``Bone.matrix_local``; ``parents``: parent index or -1, parents
    before children; ``basis`` (b, n, 4, 4): the channels' matrices at n frames."""
    pose = np.empty(basis.shape)
    for b, p in enumerate(parents):
        if p < 0:
            pose[b] = rest[b] @ basis[b]
        else:
            pose[b] = pose[p] @ (affine_inverse(rest[p]) @ rest[b]) @ basis[b]
    return pose
