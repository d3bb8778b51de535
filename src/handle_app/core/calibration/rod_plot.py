"""Figure 6.4: measured rod length against depth, drawn with OpenCV (no plotting library).

:func:`length_plot` returns a (H, W, 3) uint8 BGR image with axes, ticks, tick labels,
axis titles, the nominal length as a dashed line and one series per source (pair 1,
pair 2, merged) with a legend; :func:`write_png` writes it atomically.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from handle_app.core.calibration.rod import LengthSource, RodEvaluation
from handle_app.core.errors import CalibrationError
from handle_app.core.session.xmlio import write_bytes_atomic

PLOT_SIZE = (960, 600)
"""(width, height) in pixels."""
MARGINS = (90, 40, 60, 80)
"""left, right, top, bottom in pixels."""
FONT = cv2.FONT_HERSHEY_SIMPLEX
COLORS: dict[LengthSource, tuple[int, int, int]] = {
    LengthSource.PAIR_1: (200, 110, 30),  # blue (BGR)
    LengthSource.PAIR_2: (40, 140, 250),  # orange
    LengthSource.MERGED: (40, 160, 40),  # green
}
BLACK = (0, 0, 0)
GREY = (200, 200, 200)
WHITE = (255, 255, 255)


def nice_ticks(low: float, high: float, *, target: int = 6) -> np.ndarray:
    """Round tick positions (1, 2, 2.5 or 5 times a power of ten), the first at or
    below ``low`` and the last at or above ``high``."""
    if not high > low:
        high = low + 1.0
    raw = (high - low) / max(target, 1)
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * power >= raw)
    first = math.floor(low / step + 1e-9) * step
    last = math.ceil(high / step - 1e-9) * step
    return first + step * np.arange(round((last - first) / step) + 1)


def _label(value: float, step: float) -> str:
    decimals = max(0, -math.floor(math.log10(step) + 1e-9)) if step < 1 else 0
    if step < 1 and not float(step * 10**decimals).is_integer():
        decimals += 1
    return f"{value:.{decimals}f}"


def _dashed(image: np.ndarray, a: tuple[int, int], b: tuple[int, int], color: tuple[int, int, int]) -> None:
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    dashes = max(int(length // 12), 1)
    for k in range(dashes):
        t0, t1 = k / dashes, (k + 0.5) / dashes
        p0 = (round(a[0] + (b[0] - a[0]) * t0), round(a[1] + (b[1] - a[1]) * t0))
        p1 = (round(a[0] + (b[0] - a[0]) * t1), round(a[1] + (b[1] - a[1]) * t1))
        cv2.line(image, p0, p1, color, 1, cv2.LINE_AA)


def length_plot(evaluation: RodEvaluation, *, size: tuple[int, int] = PLOT_SIZE) -> np.ndarray:
    """(H, W, 3) uint8 BGR plot of length against depth (figure 6.4)."""
    width, height = size
    left, right, top, bottom = MARGINS
    if width < left + right + 100 or height < top + bottom + 100:
        raise CalibrationError(f"a plot of {width}x{height} pixels is too small")
    image = np.full((height, width, 3), 255, np.uint8)
    sources = [s for s in LengthSource if s in evaluation.length]
    depths = np.concatenate([evaluation.depth[s] for s in sources])
    lengths = np.concatenate(
        [evaluation.length[s] for s in sources] + [np.array([evaluation.nominal_length])]
    )
    x_ticks = nice_ticks(float(depths.min()), float(depths.max()))
    spread = max(float(np.abs(lengths - evaluation.nominal_length).max()), 0.5)
    y_ticks = nice_ticks(evaluation.nominal_length - 1.1 * spread, evaluation.nominal_length + 1.1 * spread)
    x0, x1 = float(x_ticks[0]), float(x_ticks[-1])
    y0, y1 = float(y_ticks[0]), float(y_ticks[-1])
    plot_w, plot_h = width - left - right, height - top - bottom

    def to_px(x: float, y: float) -> tuple[int, int]:
        return (
            round(left + (x - x0) / (x1 - x0) * plot_w),
            round(top + plot_h - (y - y0) / (y1 - y0) * plot_h),
        )

    x_step = float(x_ticks[1] - x_ticks[0]) if len(x_ticks) > 1 else 1.0
    y_step = float(y_ticks[1] - y_ticks[0]) if len(y_ticks) > 1 else 1.0
    for x in x_ticks:  # grid and x ticks
        px = to_px(float(x), y0)[0]
        cv2.line(image, (px, top), (px, top + plot_h), GREY, 1)
        cv2.line(image, (px, top + plot_h), (px, top + plot_h + 6), BLACK, 1)
        text = _label(float(x), x_step)
        (tw, th), _ = cv2.getTextSize(text, FONT, 0.45, 1)
        cv2.putText(image, text, (px - tw // 2, top + plot_h + 12 + th), FONT, 0.45, BLACK, 1, cv2.LINE_AA)
    for y in y_ticks:
        py = to_px(x0, float(y))[1]
        cv2.line(image, (left, py), (left + plot_w, py), GREY, 1)
        cv2.line(image, (left - 6, py), (left, py), BLACK, 1)
        text = _label(float(y), y_step)
        (tw, th), _ = cv2.getTextSize(text, FONT, 0.45, 1)
        cv2.putText(image, text, (left - 10 - tw, py + th // 2), FONT, 0.45, BLACK, 1, cv2.LINE_AA)
    cv2.rectangle(image, (left, top), (left + plot_w, top + plot_h), BLACK, 1)
    nominal_y = to_px(x0, evaluation.nominal_length)[1]
    _dashed(image, (left, nominal_y), (left + plot_w, nominal_y), BLACK)
    for source in sources:
        order = np.argsort(evaluation.depth[source])
        points = np.array(
            [to_px(float(evaluation.depth[source][k]), float(evaluation.length[source][k])) for k in order],
            np.int32,
        )
        for point in points:
            cv2.circle(image, (int(point[0]), int(point[1])), 3, COLORS[source], -1, cv2.LINE_AA)
    # titles
    title = f"Measured length of the {evaluation.nominal_length:g} mm test object against depth"
    (tw, _), _ = cv2.getTextSize(title, FONT, 0.6, 1)
    cv2.putText(image, title, ((width - tw) // 2, top - 25), FONT, 0.6, BLACK, 1, cv2.LINE_AA)
    x_title = "depth: Z of the object's midpoint in the camera 2 frame (mm)"
    (tw, _), _ = cv2.getTextSize(x_title, FONT, 0.5, 1)
    cv2.putText(image, x_title, (left + (plot_w - tw) // 2, height - 20), FONT, 0.5, BLACK, 1, cv2.LINE_AA)
    y_title = "length (mm)"
    (tw, th), _ = cv2.getTextSize(y_title, FONT, 0.5, 1)
    label = np.full((th + 10, tw + 10, 3), 255, np.uint8)
    cv2.putText(label, y_title, (5, th + 3), FONT, 0.5, BLACK, 1, cv2.LINE_AA)
    rotated = cv2.rotate(label, cv2.ROTATE_90_COUNTERCLOCKWISE)
    ry = top + (plot_h - rotated.shape[0]) // 2
    image[ry : ry + rotated.shape[0], 8 : 8 + rotated.shape[1]] = rotated
    # legend, top right inside the plot
    entries = [(s.value, COLORS[s]) for s in sources] + [(f"nominal {evaluation.nominal_length:g} mm", BLACK)]
    box_w = 30 + max(cv2.getTextSize(t, FONT, 0.45, 1)[0][0] for t, _ in entries) + 10
    box_h = 8 + 20 * len(entries)
    bx, by = left + plot_w - box_w - 10, top + 10
    cv2.rectangle(image, (bx, by), (bx + box_w, by + box_h), WHITE, -1)
    cv2.rectangle(image, (bx, by), (bx + box_w, by + box_h), BLACK, 1)
    for k, (text, color) in enumerate(entries):
        y = by + 18 + 20 * k
        if k == len(entries) - 1:
            _dashed(image, (bx + 6, y - 4), (bx + 26, y - 4), color)
        else:
            cv2.circle(image, (bx + 16, y - 4), 4, color, -1, cv2.LINE_AA)
        cv2.putText(image, text, (bx + 32, y), FONT, 0.45, BLACK, 1, cv2.LINE_AA)
    return image


def write_png(path: Path, image: np.ndarray) -> None:
    """Write the (H, W, 3) uint8 image atomically as PNG."""
    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise CalibrationError(f"{path}: the plot could not be encoded as PNG")
    write_bytes_atomic(Path(path), data.tobytes())
