"""Editing colour thresholds by hand: checking a sample before it is taken, undo and redo, and
every colour's segmentation at once (thesis 5.2.4 goes past: it showed one colour at a time).

- :func:`check_sample`: is the sample region of the colour selected? It measures the share
  of the region's pixels inside each colour's current ranges and the region's hue, and
  says no where another colour's ranges hold most of it, or where its hue is far from the
  selected colour's earlier samples.
- :class:`ThresholdHistory`: snapshots of the thresholds for undo, redo and revert to the
  saved file; consecutive edits of one slider make one step.
- :func:`segment_colors` and :func:`all_colors_image`: which colour each pixel is (and
  where two colours' ranges both hold it), painted in each colour's swatch
  (:func:`swatch_bgr`, from its own ranges); :func:`one_color_image` for one colour.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.imaging.thresholding import color_mask, color_matchers
from handle_app.core.session.color_thresholds import HUE_MAX, ColorThresholds, MarkerColor

MIN_SHARE = 0.5
"""A colour whose ranges hold at least this share of a sample's pixels claims the sample."""
HUE_TOLERANCE = 8.0
"""OpenCV hue units (0-180) a sample's hue may differ from the colour's earlier samples."""
OVERLAP_BGR = (255, 255, 255)
"""Where two colours' ranges hold a pixel, the segmentation image paints it white."""


def region_hue(region_bgr: np.ndarray) -> float:
    """The (h, w, 3) uint8 BGR region's mean hue on OpenCV's 0-180 circle (red wraps at 0)."""
    hsv = cv2.cvtColor(np.ascontiguousarray(region_bgr), cv2.COLOR_BGR2HSV)
    angles = hsv[..., 0].astype(np.float64) * (2.0 * np.pi / HUE_MAX)
    weights = hsv[..., 1].astype(np.float64) + 1.0  # grey pixels have no hue to speak of
    mean = np.arctan2((np.sin(angles) * weights).sum(), (np.cos(angles) * weights).sum())
    return float((mean * HUE_MAX / (2.0 * np.pi)) % HUE_MAX)


def hue_distance(a: float, b: float) -> float:
    """Distance of two hues on the 0-180 circle."""
    d = abs(a - b) % HUE_MAX
    return float(min(d, HUE_MAX - d))


@dataclass(frozen=True)
class SampleCheck:
    """What a sample region looks like against the colours.

    Attributes:
        ok: it may be taken as a sample of the selected colour without asking.
        message: why not (or a note), for the user; "" when all is well.
        hue: the region's hue (0-180).
        shares: colour name -> share of the region's pixels in its current ranges.
    """

    ok: bool
    message: str
    hue: float
    shares: dict[str, float]


def check_sample(
    region_bgr: np.ndarray,
    thresholds: ColorThresholds,
    selected: str,
    earlier: Sequence[np.ndarray] = (),
) -> SampleCheck:
    """Check the (h, w, 3) BGR ``region_bgr`` as a sample of colour ``selected``.

    ``earlier``: the colour's samples taken so far (BGR regions).
    """
    region = np.ascontiguousarray(region_bgr)
    hsv = cv2.cvtColor(region, cv2.COLOR_BGR2HSV)
    pixels = max(1, hsv.shape[0] * hsv.shape[1])
    shares = {m.name: float(np.count_nonzero(m.mask(hsv))) / pixels for m in color_matchers(thresholds)}
    hue = region_hue(region)
    own = shares.get(selected, 0.0)
    rivals = sorted(((s, n) for n, s in shares.items() if n != selected and s >= MIN_SHARE), reverse=True)
    if rivals and own < MIN_SHARE:
        share, name = rivals[0]
        return SampleCheck(
            False,
            f"the region looks {name}, not {selected}: {share:.0%} of its pixels are in {name}'s ranges, "
            f"{own:.0%} in {selected}'s (hue {hue:.0f})",
            hue,
            shares,
        )
    if earlier:
        before = region_hue(np.concatenate([np.asarray(e).reshape(-1, 1, 3) for e in earlier]))
        if hue_distance(hue, before) > HUE_TOLERANCE:
            return SampleCheck(
                False,
                f"its hue {hue:.0f} is {hue_distance(hue, before):.0f} from {selected}'s other samples "
                f"(hue {before:.0f}); is the {selected} plate in the box?",
                hue,
                shares,
            )
    return SampleCheck(True, "", hue, shares)


class ThresholdHistory:
    """Undo and redo steps of edited thresholds, and the saved state to revert to.

    ``record(before, key=...)`` is called before each change with the state it changes;
    changes with the same non-None ``key`` one after the other (a slider dragged) make one
    step.
    """

    def __init__(self, saved: ColorThresholds) -> None:
        self._saved = copy.deepcopy(saved)
        self._undo: list[ColorThresholds] = []
        self._redo: list[ColorThresholds] = []
        self._last_key: object | None = None

    def reset(self, saved: ColorThresholds) -> None:
        """Start over from ``saved`` (another session): no steps."""
        self._saved = copy.deepcopy(saved)
        self._undo.clear()
        self._redo.clear()
        self._last_key = None

    @property
    def can_undo(self) -> bool:
        """There is a step to undo."""
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        """There is an undone step to redo."""
        return bool(self._redo)

    @property
    def saved(self) -> ColorThresholds:
        """A copy of the saved (or first loaded) thresholds."""
        return copy.deepcopy(self._saved)

    def record(self, before: ColorThresholds, *, key: object | None = None) -> None:
        """Remember ``before`` as the state a change is about to leave (redo steps are dropped)."""
        if key is None or key != self._last_key or not self._undo:
            self._undo.append(copy.deepcopy(before))
        self._last_key = key
        self._redo.clear()

    def undo(self, current: ColorThresholds) -> ColorThresholds | None:
        """The state before the last step (``current`` becomes redoable), or None."""
        if not self._undo:
            return None
        self._redo.append(copy.deepcopy(current))
        self._last_key = None
        return self._undo.pop()

    def redo(self, current: ColorThresholds) -> ColorThresholds | None:
        """The state the last undo left (``current`` becomes undoable again), or None."""
        if not self._redo:
            return None
        self._undo.append(copy.deepcopy(current))
        self._last_key = None
        return self._redo.pop()

    def mark_saved(self, thresholds: ColorThresholds) -> None:
        """``thresholds`` were written: revert goes back to them."""
        self._saved = copy.deepcopy(thresholds)


@dataclass(frozen=True, eq=False)
class ColorSegmentation:
    """Which colour each pixel is.

    Attributes:
        labels: (H, W) int16, the index of the colour (in ``names``) holding the pixel,
            -1 for none (where several do, the first).
        overlap: (H, W) bool, two or more colours' ranges hold the pixel.
        names: the colours, in file order.
        counts: colour name -> pixels its ranges hold.
    """

    labels: np.ndarray
    overlap: np.ndarray
    names: tuple[str, ...]
    counts: dict[str, int]


def segment_colors(hsv: np.ndarray, thresholds: ColorThresholds) -> ColorSegmentation:
    """Every colour's pixels in the (H, W, 3) uint8 OpenCV HSV image at once."""
    matchers = color_matchers(thresholds)
    labels = np.full(hsv.shape[:2], -1, dtype=np.int16)
    hits = np.zeros(hsv.shape[:2], dtype=np.uint8)
    counts: dict[str, int] = {}
    for index in reversed(range(len(matchers))):  # the first colour wins where several hold
        mask = matchers[index].mask(hsv) > 0
        counts[matchers[index].name] = int(np.count_nonzero(mask))
        labels[mask] = index
        hits += mask
    names = tuple(m.name for m in matchers)
    return ColorSegmentation(labels, hits > 1, names, {n: counts[n] for n in names})


def swatch_bgr(color: MarkerColor) -> tuple[int, int, int]:
    """A colour's display swatch: its :meth:`~MarkerColor.display_hue`, bright and saturated (grey
    without ranges)."""
    hue = color.display_hue()
    if hue is None:
        return (128, 128, 128)
    pixel = np.array([[[round(hue) % 180, 230, 240]]], dtype=np.uint8)
    b, g, r = cv2.cvtColor(pixel, cv2.COLOR_HSV2BGR)[0, 0]
    return (int(b), int(g), int(r))


def segmentation_image(
    segmentation: ColorSegmentation, swatches: Sequence[tuple[int, int, int]], image_bgr: np.ndarray
) -> np.ndarray:
    """(H, W, 3) uint8 BGR: each colour's pixels in its swatch (``swatches[i]`` for ``names[i]``),
    overlaps white, everything else the image darkened to a quarter."""
    out = (np.asarray(image_bgr) // 4).astype(np.uint8)
    palette = np.array([*swatches, OVERLAP_BGR], dtype=np.uint8)
    labelled = segmentation.labels >= 0
    out[labelled] = palette[segmentation.labels[labelled]]
    out[segmentation.overlap] = palette[-1]
    return out


def all_colors_image(
    image_bgr: np.ndarray, thresholds: ColorThresholds
) -> tuple[np.ndarray, ColorSegmentation]:
    """The (H, W, 3) BGR image with every colour's pixels in its swatch and overlaps white, and the
    segmentation it shows."""
    image = np.ascontiguousarray(image_bgr)
    segmentation = segment_colors(cv2.cvtColor(image, cv2.COLOR_BGR2HSV), thresholds)
    swatches = {c.name: swatch_bgr(c) for c in thresholds.colors}
    return segmentation_image(segmentation, [swatches[n] for n in segmentation.names], image), segmentation


def one_color_image(image_bgr: np.ndarray, color: MarkerColor) -> np.ndarray:
    """The (H, W, 3) BGR image where ``color``'s ranges hold a pixel, black elsewhere."""
    image = np.ascontiguousarray(image_bgr)
    mask = color_mask(cv2.cvtColor(image, cv2.COLOR_BGR2HSV), color)
    return np.where(mask[..., None] > 0, image, 0).astype(np.uint8)
