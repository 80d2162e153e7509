# SPDX-License-Identifier: GPL-3.0-or-later
"""bpy-free conversions between `.x` material values and Principled BSDF inputs.

The importer and the exporter both use these so that a round trip is exact:
each ``*_to_*`` function has its inverse beside it.

- power (Blinn-Phong specular exponent) <-> roughness (GGX): the usual
  equivalence ``alpha_ggx**2 = 2 / (power + 2)`` with Blender's perceptual
  roughness ``alpha = roughness**2`` gives ``roughness = (2 / (power + 2)) ** 0.25``.
  power 0 (what most exporters write for "no highlight") maps to roughness 1.
- specularColor <-> (Specular IOR Level, Specular Tint): the level carries the
  colour's brightness (white gives Blender's default 0.5, black no highlight), the
  tint its hue, normalized so that its largest channel is 1.
"""

from __future__ import annotations

import math

import numpy as np

# Exponents above this give a roughness below 0.04 that Blender's GGX cannot tell apart.
MAX_POWER = 10000.0


def power_to_roughness(power: float) -> float:
    """Principled roughness for a `.x` specular exponent (negative and NaN powers count as 0)."""
    p = float(power)
    p = min(max(p, 0.0), MAX_POWER) if p == p else 0.0
    return (2.0 / (p + 2.0)) ** 0.25


def roughness_to_power(roughness: float) -> float:
    """The `.x` specular exponent for a Principled roughness; inverse of :func:`power_to_roughness`."""
    r = min(max(float(roughness), 0.0), 1.0)
    if r <= 0.0:
        return MAX_POWER
    return min(2.0 / r**4 - 2.0, MAX_POWER)


def specular_to_principled(rgb) -> tuple[float, tuple[float, float, float]]:
    """(Specular IOR Level, Specular Tint) for a `.x` specularColor."""
    c = np.clip(np.nan_to_num(np.asarray(rgb, dtype=np.float64).reshape(3), nan=0.0, posinf=2.0), 0.0, None)
    peak = float(c.max())
    if peak <= 0.0:
        return 0.0, (1.0, 1.0, 1.0)
    tint = c / peak
    return 0.5 * min(peak, 2.0), (float(tint[0]), float(tint[1]), float(tint[2]))


def principled_to_specular(level: float, tint) -> tuple[float, float, float]:
    """The `.x` specularColor for (Specular IOR Level, Specular Tint); inverse of the above."""
    c = np.asarray(tint, dtype=np.float64).reshape(-1)[:3] * (2.0 * max(float(level), 0.0))
    return (float(c[0]), float(c[1]), float(c[2]))


def is_black(rgb, eps: float = 1e-6) -> bool:
    """True when every channel is (nearly) zero."""
    return not math.isfinite(float(np.max(rgb))) or float(np.max(np.abs(rgb))) <= eps
