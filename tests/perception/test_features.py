"""Perception on synthetic images with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from rdlnav.perception import (
    FEATURE_NAMES,
    Perception,
    PerceptionCfg,
    depth_grid,
    guideline_position,
)

CFG = PerceptionCfg()
BROWN, YELLOW = (115, 94, 69), (255, 217, 0)


def test_depth_grid_means_and_variances_row_by_row() -> None:
    depth = np.full((240, 320), CFG.depth_min_m, dtype=np.float32)
    depth[0:40, 40:80] = CFG.depth_max_m  # block row 0, column 1: all far -> mean 1
    depth[200:240, 280:320:2] = CFG.depth_max_m  # last block: half far -> mean .5, var .25
    depth[40:80, 0:40] = np.nan  # no return counts as far
    grid = depth_grid(depth, CFG)
    assert grid.shape == (96,)
    assert grid[2 * 1] == pytest.approx(1.0) and grid[2 * 1 + 1] == pytest.approx(0.0)
    assert grid[2 * 8] == pytest.approx(1.0)
    assert grid[94] == pytest.approx(0.5) and grid[95] == pytest.approx(0.25)
    assert grid[0] == pytest.approx(0.0)


def test_depth_beyond_range_is_clipped_to_far() -> None:
    depth = np.full((240, 320), 50.0, dtype=np.float32)
    assert np.allclose(depth_grid(depth, CFG)[0::2], 1.0)


def test_depth_grid_refuses_wrong_size() -> None:
    with pytest.raises(ValueError, match="240x320"):
        depth_grid(np.zeros((10, 10)), CFG)


def _image_with_stripe(rows: slice, cols: slice) -> np.ndarray:
    rgb = np.empty((240, 320, 3), dtype=np.uint8)
    rgb[:] = BROWN
    rgb[rows, cols] = YELLOW
    return rgb


def test_guideline_positions_in_lowest_and_middle_rows() -> None:
    p = Perception()
    rgb = _image_with_stripe(slice(120, 240), slice(280, 320))  # column 7, rows 3..5
    f = p.compute(rgb, np.ones((240, 320), np.float32))
    assert f.guideline_visible
    assert f.expert[0] == pytest.approx(7.5 / 8) and f.expert[1] == pytest.approx(7.5 / 8)
    assert f.guide_cells[5, 7] and f.guide_cells[3, 7] and not f.guide_cells[2].any()


def test_guideline_absent_gives_not_visible_value() -> None:
    f = Perception().compute(
        _image_with_stripe(slice(0, 40), slice(0, 40)), np.ones((240, 320), np.float32)
    )
    assert f.guideline_visible  # seen in the top row only
    assert f.expert[0] == CFG.not_visible_value and f.expert[1] == CFG.not_visible_value
    blank = Perception().compute(
        _image_with_stripe(slice(0, 0), slice(0, 0)), np.ones((240, 320), np.float32)
    )
    assert not blank.guideline_visible


def test_brown_ground_and_grey_wall_are_not_guideline() -> None:
    rgb = _image_with_stripe(slice(0, 0), slice(0, 0))
    rgb[:100] = (158, 158, 168)
    assert not Perception().compute(rgb, np.ones((240, 320), np.float32)).guideline_visible


def test_position_centroid_between_two_columns() -> None:
    row = np.zeros(8)
    row[[2, 3]] = 0.5
    assert guideline_position(row, CFG) == pytest.approx(3.0 / 8)


def test_steering_history_features() -> None:
    p = Perception()
    for cmd in (30, 30, -20, 0, 30, -20):  # the last five: 30 -20 0 30 -20 -> 20
        p.record_command(cmd)
    f = p.compute(_image_with_stripe(slice(0, 0), slice(0, 0)), np.ones((240, 320), np.float32))
    assert f.expert[2] == pytest.approx(-20 / 30) and f.expert[3] == pytest.approx(20 / 150)
    p.reset()
    f = p.compute(_image_with_stripe(slice(0, 0), slice(0, 0)), np.ones((240, 320), np.float32))
    assert f.expert[2] == 0 and f.expert[3] == 0


def test_layout_is_named_and_hashed() -> None:
    assert len(FEATURE_NAMES) == 100 and FEATURE_NAMES[96] == "guide_low"
    assert (
        PerceptionCfg().layout_hash() != PerceptionCfg(block_px=20, rows=12, cols=16).layout_hash()
    )
