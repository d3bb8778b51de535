"""Colour thresholds from sample-plate images (thesis 2.4.2 and 5.2.4).

Input: for each marker colour, (about) five images of a sample plate of that colour
held at different orientations, the plate covering the 50 x 50 pixel region in the
middle of the image. Folder layout::

    PLATES_DIR/yellow_thumb/*.jpg    one folder per colour, named <colour>_<finger>
    PLATES_DIR/blue_index/*.jpg
    PLATES_DIR/red_middle/ ...

The thumb's colour also marks the wrist fixture (the glove's convention, thesis 5.1.3)
unless ``wrist_color`` names another colour.

Method (the thesis's, per colour): the centre region of every image is converted to
OpenCV HSV; per image the hue, saturation and value histograms give a lowest and a
highest bound (ignoring the ``tail_fraction`` of pixels at each end, so a few noisy
pixels do not set a bound); over the five images the lowest lower and the highest
upper bound are kept. Hue is circular: bounds are taken about the colour's circular
mean, so red, whose hues straddle 0/180, gives two lower/upper pairs. Offsets are
added: +-``hue_offset`` (5 on OpenCV's 0-180 scale = the thesis's +-10 degrees) and
``saturation_offset`` (the thesis's 10 %) below the saturation bound; only the lower
bounds of saturation and value are kept (upper 256).

Two departures, both because a plate's uniform centre never shows what a 6 mm sphere
does (the thesis found its thresholds "did not prove very stable", 5.2.4):

- the saturation bound is further multiplied by ``edge_saturation_factor`` (0.6): a
  finger marker is only 2-3 px in radius at working distance, and the camera's 4:2:2
  chroma subsampling (YUYV) and lens blur mix its edge pixels with the black glove,
  roughly halving their saturation;
- the value bound is lowered by ``value_offset`` = 30 % instead of the thesis's 15 %,
  for the shaded side of the sphere ("the addition of an offset ... did not fully
  account for the effect of shadows", 2.4.2). The scene is black apart from the
  markers (thesis 5.1.4), so low value bounds do not let the background in.

On the synthetic rig these give 100 % of the visible markers of a hand session
segmented (the thesis's 10 % / 15 % offsets: 98.6 %).

Improvement over the thesis: where two colours' widened hue ranges overlap (red and
orange) but their measured ranges do not, the offsets are trimmed to meet halfway in
the gap, and a warning says so; where even the measured ranges overlap, the colours
cannot be told apart by hue and a warning says that (the thresholds are written as
measured, for manual adjustment).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from handle_app.core.calibration.checkerboard import list_images
from handle_app.core.errors import CalibrationError, ImageError
from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.session.color_thresholds import (
    HUE_MAX,
    SV_MAX,
    ColorThresholds,
    HsvBound,
    HsvRange,
    MarkerColor,
    write_color_thresholds,
)

ROI_SIZE = 50
"""Side of the centre region in pixels (thesis 5.2.4)."""
SAMPLES_PER_COLOR = 5
HUE_OFFSET = 5.0
SATURATION_OFFSET = 0.10
EDGE_SATURATION_FACTOR = 0.6
VALUE_OFFSET = 0.30
TAIL_FRACTION = 0.002
MIN_PLATE_SATURATION = 40
"""A centre pixel less saturated than this (0-255) is not plate: grey, white or black."""
MAX_NON_PLATE_FRACTION = 0.05
MAX_HUE_SPREAD = 30.0
"""Largest hue spread (0-180 scale) one plate's centre region may show."""


@dataclass(frozen=True)
class ThresholdOptions:
    """How the thresholds are derived (module docstring).

    Attributes:
        roi_size: side in pixels of the centre region.
        hue_offset: added on both sides of the hue range, OpenCV 0-180 units.
        saturation_offset, value_offset: fractions taken off the lower bounds.
        edge_saturation_factor: further factor on the saturation bound (marker edges).
        tail_fraction: fraction of a region's pixels ignored at each end of a histogram.
        resolve_overlaps: trim the offsets of two colours whose hue ranges overlap.
        wrist_color: the colour marking the wrist fixture (None: the thumb's).
    """

    roi_size: int = ROI_SIZE
    hue_offset: float = HUE_OFFSET
    saturation_offset: float = SATURATION_OFFSET
    edge_saturation_factor: float = EDGE_SATURATION_FACTOR
    value_offset: float = VALUE_OFFSET
    tail_fraction: float = TAIL_FRACTION
    resolve_overlaps: bool = True
    wrist_color: str | None = None

    def __post_init__(self) -> None:
        if self.roi_size < 4:
            raise CalibrationError(f"the centre region must be at least 4 pixels wide, not {self.roi_size}")
        if not 0.0 <= self.tail_fraction < 0.5:
            raise CalibrationError(f"tail fraction must be in [0, 0.5), is {self.tail_fraction}")
        for name in ("hue_offset", "saturation_offset", "value_offset"):
            if not getattr(self, name) >= 0.0:
                raise CalibrationError(f"{name.replace('_', ' ')} must not be negative")
        if not 0.0 < self.edge_saturation_factor <= 1.0:
            raise CalibrationError(
                f"edge saturation factor must be in (0, 1], is {self.edge_saturation_factor}"
            )


@dataclass(frozen=True)
class SampleBounds:
    """One sample image's centre-region bounds.

    Attributes:
        image: the file.
        hue: (low, high) relative to the colour's circular mean hue, OpenCV units.
        saturation, value: (low, high), 0-255.
    """

    image: Path
    hue: tuple[float, float]
    saturation: tuple[float, float]
    value: tuple[float, float]


@dataclass(eq=False)
class ColorCalibration:
    """What was measured and derived for one colour.

    Attributes:
        name, finger, wrist: the colour, its finger, whether it marks the wrist.
        centre_hue: circular mean hue of all its samples (0-180).
        measured_hue: (low, high) hue over the samples before offsets, unwrapped
            about ``centre_hue`` (so low may be below 0 or high above 180).
        hue: (low, high) after offsets (and trimming), same unwrapped scale;
            ``high`` is exclusive.
        saturation_low, value_low: lower bounds after offsets.
        samples: per-image bounds.
    """

    name: str
    finger: Finger
    wrist: bool
    centre_hue: float
    measured_hue: tuple[float, float]
    hue: tuple[float, float]
    saturation_low: float
    value_low: float
    samples: list[SampleBounds] = field(default_factory=list)

    def ranges(self) -> list[HsvRange]:
        """The lower/upper pairs in the session format (two where hue crosses 0/180)."""
        low, high = self.hue
        pieces: list[tuple[float, float]]
        if low < 0.0:
            pieces = [(low + HUE_MAX, HUE_MAX), (0.0, high)]
        elif high > HUE_MAX:
            pieces = [(low, HUE_MAX), (0.0, high - HUE_MAX)]
        else:
            pieces = [(low, high)]
        s, v = round(self.saturation_low, 1), round(self.value_low, 1)
        return [
            HsvRange(HsvBound(round(lo, 2), s, v), HsvBound(round(hi, 2), SV_MAX, SV_MAX))
            for lo, hi in pieces
            if hi - lo > 1e-9
        ]

    def marker_color(self) -> MarkerColor:
        """This colour as :class:`MarkerColor`."""
        return MarkerColor(name=self.name, finger=self.finger, ranges=self.ranges(), wrist=self.wrist)


@dataclass(eq=False)
class ThresholdCalibration:
    """The calibrated thresholds and what is worth knowing about them.

    Attributes:
        colors: per colour, in folder order.
        warnings: overlaps (trimmed or not), sample counts other than five.
    """

    colors: list[ColorCalibration]
    warnings: list[str] = field(default_factory=list)

    @property
    def thresholds(self) -> ColorThresholds:
        """The session format's ``color_thresholds.xml`` content."""
        return ColorThresholds(colors=[c.marker_color() for c in self.colors])


def centre_region(image: np.ndarray, size: int) -> np.ndarray:
    """The (size, size, ...) centre of an (H, W, ...) image.

    Raises:
        CalibrationError: the image is smaller than the region.
    """
    height, width = image.shape[:2]
    if height < size or width < size:
        raise CalibrationError(f"image of {width}x{height} is smaller than the {size}x{size} centre region")
    top, left = (height - size) // 2, (width - size) // 2
    return image[top : top + size, left : left + size]


def _read_bgr(path: Path) -> np.ndarray:
    data = np.fromfile(str(path), dtype=np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if image is None:
        raise ImageError(f"{path}: cannot be read as an image; replace or remove it")
    return image


def _histogram_bounds(values: np.ndarray, bins: int, tail: float) -> tuple[float, float]:
    """(lowest, highest) integer bin holding pixels, ignoring ``tail`` of them at each end."""
    histogram = np.bincount(values.astype(np.int64).ravel(), minlength=bins)
    cumulative = np.cumsum(histogram)
    total = cumulative[-1]
    cut = tail * total
    low = int(np.searchsorted(cumulative, cut, side="right"))
    high = int(np.searchsorted(cumulative, total - cut, side="left"))
    return float(low), float(high)


def circular_mean_hue(hues: np.ndarray) -> float:
    """Circular mean of OpenCV hues (0-180 circle), in [0, 180)."""
    angles = np.asarray(hues, np.float64) * (2.0 * np.pi / HUE_MAX)
    mean = math.atan2(float(np.sin(angles).mean()), float(np.cos(angles).mean()))
    return (mean * HUE_MAX / (2.0 * np.pi)) % HUE_MAX


def unwrap_hue(hues: np.ndarray, centre: float) -> np.ndarray:
    """Hues as signed offsets from ``centre`` in [-90, 90) (0-180 circle)."""
    return (np.asarray(hues, np.float64) - centre + HUE_MAX / 2) % HUE_MAX - HUE_MAX / 2


def plate_region_hsv(image: np.ndarray, size: int, *, label: str) -> np.ndarray:
    """(size, size, 3) uint8 HSV centre region of one (H, W, 3) uint8 BGR image, checked to be plate.

    Raises:
        CalibrationError: the centre region is not (mostly) covered by a saturated
            plate of one hue, or the image is smaller than the region (``label`` names it).
    """
    try:
        roi = centre_region(image, size)
    except CalibrationError as error:
        raise CalibrationError(f"{label}: {error}") from None
    hsv = cv2.cvtColor(np.ascontiguousarray(roi), cv2.COLOR_BGR2HSV)
    grey = float(np.mean(hsv[..., 1] < MIN_PLATE_SATURATION))
    if grey > MAX_NON_PLATE_FRACTION:
        raise CalibrationError(
            f"{label}: {grey:.0%} of the {size}x{size} centre region is grey, white or black, not a "
            "coloured plate; hold the plate so that it covers the image centre"
        )
    hues = hsv[..., 0].ravel()
    offsets = unwrap_hue(hues, circular_mean_hue(hues))
    spread = float(np.percentile(offsets, 99) - np.percentile(offsets, 1))
    if spread > MAX_HUE_SPREAD:
        raise CalibrationError(
            f"{label}: the centre region holds hues {spread:.0f} apart (0-180 scale); it must show "
            "one plate colour only"
        )
    return hsv


def sample_regions(paths: list[Path], size: int) -> list[np.ndarray]:
    """(size, size, 3) uint8 HSV centre regions of the images, each checked to be plate.

    Raises:
        CalibrationError: an image's centre region is not (mostly) covered by a
            saturated plate of one hue, or the image is smaller than the region.
    """
    return [plate_region_hsv(_read_bgr(path), size, label=str(path)) for path in paths]


def _color_from_regions(
    name: str,
    finger: Finger,
    labels: list[Path],
    regions: list[np.ndarray],
    *,
    wrist: bool,
    options: ThresholdOptions,
) -> ColorCalibration:
    # an integer centre keeps the measured bounds whole hues
    centre = float(round(circular_mean_hue(np.concatenate([r[..., 0].ravel() for r in regions])))) % HUE_MAX
    samples = []
    for path, hsv in zip(labels, regions, strict=True):
        offsets = unwrap_hue(hsv[..., 0].ravel(), centre).astype(np.int64) + 90
        h_lo, h_hi = _histogram_bounds(offsets, 180, options.tail_fraction)
        samples.append(
            SampleBounds(
                image=path,
                hue=(h_lo - 90.0, h_hi - 90.0),
                saturation=_histogram_bounds(hsv[..., 1], 256, options.tail_fraction),
                value=_histogram_bounds(hsv[..., 2], 256, options.tail_fraction),
            )
        )
    measured = (centre + min(s.hue[0] for s in samples), centre + max(s.hue[1] for s in samples))
    saturation = min(s.saturation[0] for s in samples)
    value = min(s.value[0] for s in samples)
    return ColorCalibration(
        name=name,
        finger=finger,
        wrist=wrist,
        centre_hue=centre,
        measured_hue=measured,
        # the upper bound is exclusive: +1 keeps the highest measured integer hue inside
        hue=(measured[0] - options.hue_offset, measured[1] + options.hue_offset + 1.0),
        saturation_low=math.floor(
            saturation * (1.0 - options.saturation_offset) * options.edge_saturation_factor
        ),
        value_low=math.floor(value * (1.0 - options.value_offset)),
        samples=samples,
    )


def calibrate_color(
    name: str, finger: Finger, paths: list[Path], *, wrist: bool, options: ThresholdOptions
) -> ColorCalibration:
    """One colour's thresholds from its sample images (module docstring)."""
    regions = sample_regions(paths, options.roi_size)
    return _color_from_regions(name, finger, list(paths), regions, wrist=wrist, options=options)


def calibrate_color_samples(
    name: str,
    finger: Finger,
    images: Sequence[np.ndarray],
    *,
    wrist: bool = False,
    options: ThresholdOptions | None = None,
) -> ColorCalibration:
    """One colour's thresholds from in-memory sample images (a live view's samples).

    The same method as :func:`calibrate_color` (module docstring); each image is an
    (H, W, 3) uint8 BGR frame or the (roi_size, roi_size, 3) region itself, and its
    centre region is used. Samples are labelled ``sample 1`` ... in the result.

    Raises:
        CalibrationError: no samples, or a sample's centre region is not covered by a
            plate of one colour (named by its number).
    """
    options = options or ThresholdOptions()
    if not images:
        raise CalibrationError(f"colour '{name}': no samples taken; take {SAMPLES_PER_COLOR} of its plate")
    labels = [Path(f"sample {k + 1}") for k in range(len(images))]
    regions = []
    for label, image in zip(labels, images, strict=True):
        array = np.asarray(image)
        if array.ndim != 3 or array.shape[2] != 3 or array.dtype != np.uint8:
            raise CalibrationError(
                f"colour '{name}', {label}: expected an (H, W, 3) uint8 BGR image, got {array.dtype} "
                f"{array.shape}"
            )
        regions.append(plate_region_hsv(array, options.roi_size, label=f"colour '{name}', {label}"))
    return _color_from_regions(name, finger, labels, regions, wrist=wrist, options=options)


def _shift_near(interval: tuple[float, float], centre: float) -> tuple[float, float]:
    """``interval`` moved by a multiple of 180 so its middle is within 90 of ``centre``."""
    middle = (interval[0] + interval[1]) / 2.0
    shift = HUE_MAX * round((centre - middle) / HUE_MAX)
    return (interval[0] + shift, interval[1] + shift)


def resolve_overlaps(colors: list[ColorCalibration], *, trim: bool) -> list[str]:
    """Find (and where ``trim``, remove) overlaps of widened hue ranges; the warnings.

    Two colours' ranges are compared on the unwrapped scale of the first (the second
    moved by a multiple of 180). Where they overlap but the measured ranges leave a
    gap, the lower colour's exclusive upper bound and the higher colour's inclusive
    lower bound are both set to the middle of the gap.
    """
    warnings = []
    for i, a in enumerate(colors):
        for b in colors[i + 1 :]:
            a_hue, a_measured = a.hue, a.measured_hue
            shift = _shift_near(b.hue, (a_hue[0] + a_hue[1]) / 2.0)[0] - b.hue[0]
            b_hue = (b.hue[0] + shift, b.hue[1] + shift)
            b_measured = (b.measured_hue[0] + shift, b.measured_hue[1] + shift)
            if not max(a_hue[0], b_hue[0]) < min(a_hue[1], b_hue[1]):
                continue
            a_is_low = sum(a_measured) <= sum(b_measured)
            low_measured, high_measured = (a_measured, b_measured) if a_is_low else (b_measured, a_measured)
            gap = high_measured[0] - (low_measured[1] + 1.0)  # measured bounds are inclusive integers
            if gap < 0.0 or not trim:
                reason = (
                    "their measured hues overlap too, so they cannot be told apart by hue; adjust the "
                    "thresholds by hand or choose more distinct colours"
                    if gap < 0.0
                    else "left as measured"
                )
                warnings.append(f"hue ranges of '{a.name}' and '{b.name}' overlap; {reason}")
                continue
            middle = low_measured[1] + 1.0 + gap / 2.0
            if a_is_low:
                a_hue, b_hue = (a_hue[0], min(a_hue[1], middle)), (max(b_hue[0], middle), b_hue[1])
            else:
                b_hue, a_hue = (b_hue[0], min(b_hue[1], middle)), (max(a_hue[0], middle), a_hue[1])
            a.hue = a_hue
            b.hue = (b_hue[0] - shift, b_hue[1] - shift)
            warnings.append(
                f"hue ranges of '{a.name}' and '{b.name}' overlapped after the offsets; both were trimmed "
                f"to meet at hue {middle % HUE_MAX:.1f} (the middle of the gap between the measured hues)"
            )
    return warnings


def parse_color_folder(folder: Path) -> tuple[str, Finger]:
    """``red_middle`` -> ("red", Finger.MIDDLE)."""
    name, _, finger_text = folder.name.rpartition("_")
    fingers = " ".join(f.value for f in FINGERS)
    if not name or not finger_text:
        raise CalibrationError(
            f"{folder}: a plate folder is named <colour>_<finger> (finger one of {fingers})"
        )
    try:
        return name, Finger(finger_text)
    except ValueError:
        raise CalibrationError(f"{folder}: '{finger_text}' is not a finger; fingers are {fingers}") from None


def calibrate_thresholds(
    plates_dir: Path, *, options: ThresholdOptions | None = None
) -> ThresholdCalibration:
    """Thresholds of every colour folder in ``plates_dir`` (module docstring).

    Raises:
        CalibrationError: no colour folders, a badly named folder, a finger or colour
            given twice, a finger missing, a folder without images, an image whose
            centre is not covered by a plate.
    """
    options = options or ThresholdOptions()
    plates_dir = Path(plates_dir)
    if not plates_dir.is_dir():
        raise CalibrationError(f"{plates_dir}: no such folder of colour-plate images")
    folders = sorted(p for p in plates_dir.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not folders:
        raise CalibrationError(
            f"{plates_dir}: holds no colour folders; expected one folder per colour named <colour>_<finger>, "
            "e.g. blue_index"
        )
    parsed = [(folder, *parse_color_folder(folder)) for folder in folders]
    for k, (folder, name, finger) in enumerate(parsed):
        for other, other_name, other_finger in parsed[:k]:
            if other_finger is finger:
                raise CalibrationError(f"{folder} and {other}: both are for the {finger.value} finger")
            if other_name == name:
                raise CalibrationError(f"{folder} and {other}: colour '{name}' is given twice")
    missing = [f.value for f in FINGERS if not any(p[2] is f for p in parsed)]
    if missing:
        raise CalibrationError(
            f"{plates_dir}: no plate folder for the finger(s) {', '.join(missing)}; "
            "every finger needs a colour"
        )
    wrist_name = options.wrist_color or next(name for _, name, finger in parsed if finger is Finger.THUMB)
    if not any(name == wrist_name for _, name, _ in parsed):
        raise CalibrationError(f"wrist colour '{wrist_name}' has no plate folder in {plates_dir}")
    warnings = []
    colors = []
    for folder, name, finger in parsed:
        paths = list_images(folder)
        if len(paths) != SAMPLES_PER_COLOR:
            warnings.append(
                f"{folder.name}: {len(paths)} sample images, the method expects {SAMPLES_PER_COLOR} "
                "(one per plate orientation)"
            )
        colors.append(calibrate_color(name, finger, paths, wrist=name == wrist_name, options=options))
    warnings += resolve_overlaps(colors, trim=options.resolve_overlaps)
    return ThresholdCalibration(colors=colors, warnings=warnings)


def write_threshold_calibration(path: Path, calibration: ThresholdCalibration) -> None:
    """Write the thresholds atomically as ``color_thresholds.xml``.

    Raises:
        CalibrationError: a colour ended with no usable hue range (nothing is written).
    """
    thresholds = calibration.thresholds
    for color in thresholds.colors:
        if not color.ranges:
            raise CalibrationError(f"colour '{color.name}' has no hue range left; nothing was written")
    problems = thresholds.problems_for_session()
    if problems:
        raise CalibrationError(f"{Path(path).name}: {problems[0]}; nothing was written")
    write_color_thresholds(Path(path), thresholds)


def threshold_report(calibration: ThresholdCalibration) -> str:
    """One block per colour: measured and final bounds, per-image bounds, warnings."""
    lines = []
    for color in calibration.colors:
        wrist = ", wrist" if color.wrist else ""
        lines.append(
            f"{color.name} ({color.finger.value}{wrist}): measured hue {color.measured_hue[0] % HUE_MAX:.0f}"
            f"-{color.measured_hue[1] % HUE_MAX:.0f}, thresholds "
            + "; ".join(
                f"H {r.lower.hue:g}-{r.upper.hue:g} S >= {r.lower.saturation:g} V >= {r.lower.value:g}"
                for r in color.ranges()
            )
        )
        for sample in color.samples:
            lines.append(
                f"    {sample.image.name}: hue {(color.centre_hue + sample.hue[0]) % HUE_MAX:.0f}-"
                f"{(color.centre_hue + sample.hue[1]) % HUE_MAX:.0f}, saturation "
                f"{sample.saturation[0]:.0f}-{sample.saturation[1]:.0f}, value "
                f"{sample.value[0]:.0f}-{sample.value[1]:.0f}"
            )
    for warning in calibration.warnings:
        lines.append(f"warning: {warning}")
    return "\n".join(lines)
