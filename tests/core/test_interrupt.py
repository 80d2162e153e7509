# SPDX-License-Identifier: GPL-3.0-or-later
"""x_convert's SIGINT handling without Blender: a real SIGINT to this process."""

from __future__ import annotations

import os
import signal

import pytest
from io_scene_x.cli import interrupt


def _ctrl_c() -> None:
    os.kill(os.getpid(), signal.SIGINT)


def test_a_ctrl_c_inside_a_deferred_block_comes_when_the_block_ends():
    steps = []
    with interrupt.Handling(), pytest.raises(KeyboardInterrupt):
        with interrupt.deferred():
            steps.append("counted")
            _ctrl_c()
            steps.append("printed")  # the Ctrl-C waits for the whole step
        steps.append("after")  # not reached: it is raised when the block ends
    assert steps == ["counted", "printed"]
    assert interrupt.interrupted()


def test_a_ctrl_c_outside_a_deferred_block_comes_at_once_and_none_is_left_pending():
    with interrupt.Handling():
        with interrupt.deferred():
            pass  # no Ctrl-C here: leaving raises nothing
        with pytest.raises(KeyboardInterrupt):
            _ctrl_c()
            raise AssertionError("the Ctrl-C should have come before this line")
        with interrupt.deferred():
            pass  # the Ctrl-C above was raised, not held: nothing pending


def test_nested_deferred_blocks_raise_once_at_the_outer_end():
    steps = []
    with interrupt.Handling(), pytest.raises(KeyboardInterrupt):
        with interrupt.deferred():
            with interrupt.deferred():
                _ctrl_c()
            steps.append("inner ended")
        steps.append("after")
    assert steps == ["inner ended"]

