# SPDX-License-Identifier: GPL-3.0-or-later
"""common.axes: where file coordinates meet Blender's (no bpy)."""

from __future__ import annotations

import numpy as np
import pytest
from io_scene_x.common import axes
from io_scene_x.common.anim_math import affine_inverse


def test_the_default_axes_put_file_y_up():
    conv = axes.conversion("-Z", "Y")
    np.testing.assert_array_equal(conv @ [1.0, 2.0, 3.0], [1.0, 3.0, 2.0])  # (x, y, z) -> (x, z, y)
    assert axes.flips_winding(conv)


def test_perpendicular_axes_only():
    with pytest.raises(ValueError, match="not perpendicular"):
        axes.axis_conversion("Y", "-Y")


def test_batched_matrices_equal_one_by_one_and_invert():
    rng = np.random.default_rng(7)
    conv = axes.conversion("Y", "Z") * 2.5
    mats = np.zeros((5, 4, 4))
    mats[:, :3, :3] = rng.normal(size=(5, 3, 3))
    mats[:, 3, :3] = rng.normal(size=(5, 3))
    mats[:, 3, 3] = 1
    batch = axes.matrix_to_blender(mats, conv)
    for m, b in zip(mats, batch, strict=True):
        np.testing.assert_allclose(b, axes.matrix_to_blender(m, conv), atol=1e-12)
        np.testing.assert_allclose(affine_inverse(b), np.linalg.inv(b), atol=1e-9)
    np.testing.assert_allclose(axes.matrix_from_blender(batch, conv), mats, atol=1e-12)


def test_the_conversion_inverse_is_lapack_s_for_every_conversion():
    # The inverse is computed once per conversion (a 4x4 LAPACK call costs 0.1-0.4 ms) and must
    # stay the one of the conversion asked for, not of one seen before.
    m = np.random.default_rng(3).normal(size=(5, 4, 4))
    for forward, up, scale in (("-Z", "Y", 1.0), ("Y", "Z", 2.5), ("-Z", "Y", 0.01), ("X", "-Y", 3.0)):
        conv = axes.conversion(forward, up) * scale
        c4 = axes.embed(conv)
        expected = c4 @ np.swapaxes(m, -1, -2) @ np.linalg.inv(c4)
        np.testing.assert_array_equal(axes.matrix_to_blender(m, conv), expected)
        np.testing.assert_allclose(axes.matrix_from_blender(expected, conv), m, rtol=1e-12, atol=1e-12)


_AXIS_NAMES = ("X", "Y", "Z", "-X", "-Y", "-Z")
_CONVERSIONS = [(f, u) for f in _AXIS_NAMES for u in _AXIS_NAMES if f.lstrip("-") != u.lstrip("-")]


@pytest.mark.parametrize(("forward", "up"), _CONVERSIONS)
def test_apply_linear_is_the_matrix_product_bit_for_bit_for_every_conversion(forward, up):
    # Points go through einsum (no BLAS threads): for the 24 axis conversions times a scale the
    # values are the product's exactly, zeros, infinities and the float32 cast included.
    rng = np.random.default_rng(11)
    pts = rng.normal(size=(5000, 3)) * 10.0 ** rng.integers(-30, 30, size=(5000, 1))
    pts[:4] = [[0.0, -0.0, 1.0], [np.inf, 1.0, -2.0], [1e308, -1e308, 3.0], [5e-324, 0.0, -5e-324]]
    for scale in (1.0, 0.01, 2.5):
        conv = axes.conversion(forward, up) * scale
        with np.errstate(all="ignore"):  # 1e308 x 2.5, inf x 0 and the float32 cast: alike in both
            got = axes.apply_linear(pts, conv)
            want = pts @ conv.T
            np.testing.assert_array_equal(got, want)
            np.testing.assert_array_equal(got.astype(np.float32), want.astype(np.float32))


def test_apply_linear_of_any_matrix_is_the_product_within_rounding():
    rng = np.random.default_rng(12)
    rows, m = rng.normal(size=(1000, 3)), rng.normal(size=(3, 3))
    np.testing.assert_allclose(axes.apply_linear(rows, m), rows @ m.T, rtol=1e-13, atol=1e-13)
    one = axes.apply_linear(rows[:1].astype(np.float32), m.astype(np.float32))
    assert one.dtype == np.float32 and one.shape == (1, 3)
