# SPDX-License-Identifier: GPL-3.0-or-later
"""timebase.frame_grid: the frame rate follows what most keys say (no bpy)."""

from __future__ import annotations

import numpy as np
import pytest
from io_scene_x.common import timebase

TPS = 4800


def grid(*times):
    return timebase.frame_grid([np.asarray(t, dtype=np.int64) for t in times], TPS)


def test_one_half_frame_key_keeps_the_24_fps_grid():
    t = np.r_[np.arange(1, 11) * 200, 1100]  # frames 1..10 at 24 fps and one key at 5.5
    step, how = grid(np.sort(t))
    assert step == 200  # 24 fps, not the gcd's 100 (48 fps)
    assert how == "10 of 11 key times are on its 200-tick grid of whole frames; 1 keeps a fractional frame"


def test_two_off_grid_keys_among_many_still_keep_it():
    t = np.sort(np.r_[np.arange(0, 21) * 200, 1100, 1500])
    assert grid(t)[0] == 200


def test_a_true_48_fps_file_stays_48():
    step, how = grid(np.arange(0, 41) * 100)  # a key every half frame of 24 fps: all on 100
    assert step == 100 and TPS / step == 48
    assert how == "every key time is on its 100-tick grid of whole frames"


def test_half_the_keys_between_frames_is_a_finer_grid():
    # Keys at every whole and every half frame in the first half: not "a few" off-grid keys.
    t = np.unique(np.r_[np.arange(0, 11) * 200, np.arange(0, 11) * 200 + 100])
    assert grid(t)[0] == 100


def test_constant_step_partners_are_not_counted():
    """The exporter writes a key one tick before a constant step (1199 before 1200): the grid
    is the other keys' (200 ticks, 24 fps), and the count leaves the partners out."""
    step, how = grid(np.array([200, 1199, 1200, 1999, 2000]))
    assert step == 200
    assert how.startswith("every key time")


def test_30_fps_keys_every_3_frames():
    step, _ = grid(np.arange(0, 10) * 480)
    assert step == 480
    assert timebase.playable_rate(TPS / step) == 30


@pytest.mark.parametrize("times", [[0, 7, 19, 4000], [0.5, 1.5]])
def test_no_grid(times):
    assert timebase.frame_grid([np.asarray(times)], TPS) is None


def test_the_most_common_step_when_no_grid_holds_three_quarters():
    # gcd 10 (480 fps) is unplayable; 160 holds 4 of 6 (2/3): still the rate, as before.
    t = np.array([0, 160, 320, 480, 490, 650])
    step, how = grid(t)
    assert step == 160 and how.startswith("4 of 6 key times")


def test_keys_at_every_tick_are_on_the_one_tick_grid():
    """Luanti's mobs are keyed at every tick with AnimTicksPerSecond 30 (mobs_human.x): the scene
    plays 30 fps with one frame a tick, so the mod's frame ranges stay the file's; every key has
    a key one tick after it, which does not make them constant-step partners."""
    step, how = timebase.frame_grid([np.arange(0, 221), np.arange(0, 221, 5)], 30)
    assert step == 1.0 and timebase.playable_rate(30 / step) == 30
    assert how == "every key time is on its 1-tick grid of whole frames"


def test_one_frame_a_tick_when_every_tick_is_keyed():
    assert timebase.grid_rate(23, 1.0) == 23  # not doubled to 46: frame numbers stay the file's
    assert timebase.grid_rate(4800, 480.0) == 30 and timebase.grid_rate(10, 5.0) == 24
