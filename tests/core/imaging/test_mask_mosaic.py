"""The colours' masks side by side: tiles hold each window's foreground, coordinates map back."""

from __future__ import annotations

import numpy as np

from handle_app.core.imaging.coverage import (
    LINEAR_GAMMA,
    CoverageImage,
    coverage_axis,
    coverage_signal,
    linear_light,
)
from handle_app.core.imaging.mask_mosaic import GAP_PX, RING_PX, MaskWindow, mask_mosaic
from handle_app.core.imaging.region_table import region_table


def test_tiles_hold_the_foreground_and_map_back() -> None:
    value = (np.arange(80 * 100) % 251).astype(np.uint8).reshape(80, 100)
    first = np.zeros((60, 70), np.uint8)
    first[10:15, 20:26] = 255
    second = np.zeros((80, 100), np.uint8)
    second[0:4, 90:100] = 255  # touches the region of interest's corner: the ring is clipped
    empty = np.zeros((80, 100), np.uint8)
    windows = [
        MaskWindow(0, first, first, x0=5, y0=7),
        MaskWindow(1, empty, empty),
        MaskWindow(2, second, second),
    ]
    mosaic = mask_mosaic(windows, value)
    assert mosaic is not None
    assert [t.key for t in mosaic.tiles] == [0, 2]  # the empty window has no tile
    a, b = mosaic.tiles
    expected = (5 + 20 - RING_PX, 7 + 10 - RING_PX, 5 + 26 + RING_PX, 7 + 15 + RING_PX)
    assert (a.x0, a.y0, a.x1, a.y1) == expected
    assert (b.x0, b.y0, b.x1, b.y1) == (89, 0, 100, 5)
    assert b.canvas_x == (a.x1 - a.x0) + GAP_PX
    assert mosaic.tile_at(0) is a and mosaic.tile_at(b.canvas_x + 3) is b
    # the V channel comes along with each tile
    assert mosaic.value is not None
    np.testing.assert_array_equal(mosaic.value[: a.y1 - a.y0, : a.x1 - a.x0], value[a.y0 : a.y1, a.x0 : a.x1])
    table = region_table(mosaic.closed, unclosed=mosaic.unclosed)
    corners = sorted(mosaic.tile_at(int(x)).to_mask(float(x), float(y)) for x, y in table.bbox[:, :2])
    assert corners == [(5 + 20, 7 + 10), (90, 0)]
    assert sorted(table.area.tolist()) == [30.0, 40.0]


def test_no_foreground_gives_none() -> None:
    empty = np.zeros((8, 8), np.uint8)
    assert mask_mosaic([MaskWindow(0, empty, empty)], empty) is None


def test_each_tile_brings_its_filtered_bgr_and_colour() -> None:
    value = np.zeros((40, 50), np.uint8)
    bgr = np.zeros((40, 50, 3), np.uint8)
    bgr[..., 2] = 200  # red everywhere
    masks = []
    for key in range(2):
        mask = np.zeros((40, 50), np.uint8)
        mask[5 + 10 * key : 9 + 10 * key, 10:14] = 255
        masks.append(mask)
    red, grey = coverage_axis([(170.0, 180.0, 100.0), (0.0, 10.0, 100.0)]), (1 / 3, 1 / 3, 1 / 3)
    coverage = CoverageImage.of(bgr, [red, grey])
    mosaic = mask_mosaic([MaskWindow(k, masks[k], masks[k]) for k in range(2)], value, coverage)
    assert mosaic is not None and mosaic.coverage is not None
    canvas = mosaic.coverage
    red_light = (200 / 255) ** LINEAR_GAMMA
    expected = {0: red_light, 1: red_light / 3}  # red's own axis: all of it; brightness: the mean
    for tile in mosaic.tiles:
        columns = slice(tile.canvas_x, tile.canvas_x + tile.x1 - tile.x0)
        assert np.all(canvas.column_key[columns] == tile.key)
        part = canvas.bgr[: tile.y1 - tile.y0, columns]
        np.testing.assert_array_equal(part, bgr[tile.y0 : tile.y1, tile.x0 : tile.x1])
        signal = coverage_signal(linear_light(part), canvas.axes[tile.key])
        np.testing.assert_allclose(signal, expected[tile.key], rtol=1e-5)
    first = mosaic.tiles[0]
    assert np.all(canvas.bgr[:, first.x1 - first.x0 : mosaic.tiles[1].canvas_x] == 0)
    without = mask_mosaic([MaskWindow(0, masks[0], masks[0])], value)
    assert without is not None and without.coverage is None
    no_value = mask_mosaic([MaskWindow(0, masks[0], masks[0])])
    assert no_value is not None and no_value.value is None
