"""Write a complete synthetic session: the rendered frames, the calibration, the truth.

:func:`synthesize_session` renders a motion through the synthetic rig and writes a
session in the session format (root.xml, calibration.xml, the rendered subject's
hand_dimensions.xml, thresholds for the glove's colours under the scene's lighting, the
rig's p1/p2_stereo.xml, cam_N/data.xml with JPEG frames) plus ``ground_truth.json``
(:mod:`handle_app.core.synth.ground_truth`). ``SynthOptions.variant`` chooses the
cameras, rig, fixture, glove, hand, placement, lighting and background
(:mod:`handle_app.core.synth.variants`; by default the thesis set-up).

Rendering runs in worker processes, frame sets in parallel; files are written by the
calling process in frame order. Every frame's noise comes from its own generator
seeded by (seed, frame, camera), so a session is the same whatever the worker count.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from handle_app.core.errors import SynthError
from handle_app.core.hand.anatomy import Handedness
from handle_app.core.processes import process_pool
from handle_app.core.session import (
    CalibrationSet,
    CameraDescription,
    FrameRecord,
    HandDimensions,
    Session,
    frame_file_name,
)
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.ground_truth import FILE_NAME as TRUTH_FILE
from handle_app.core.synth.ground_truth import (
    FrameTruth,
    GroundTruth,
    MarkerTruth,
    clean_views,
    write_ground_truth,
)
from handle_app.core.synth.motions import FrameContent, Motion, motion_frames
from handle_app.core.synth.render import MarkerVisibility, Rendering, render_backdrop, render_rig
from handle_app.core.synth.rig import Rig
from handle_app.core.synth.scene import MarkerId, Quad, Scene
from handle_app.core.synth.sensor import JPEG_QUALITY, NOISE_SIGMA, SensorModel, capture_bgr, encode_jpeg
from handle_app.core.synth.skeleton import hand_skeleton
from handle_app.core.synth.variants import (
    RigSpec,
    Variant,
    lighting_of,
    place_frames,
    variant_dimensions,
    variant_rig,
)

START_TIME = 1765620000.0
"""Unix time of the synthetic sessions' first frame (fixed, so sessions are reproducible)."""

ProgressCallback = Callable[[int, int], None]


@dataclass(frozen=True)
class SynthOptions:
    """What to render.

    Attributes:
        motion: the motion (see :class:`Motion`).
        frames: number of frame sets, > 0.
        seed: seeds the motion's variations and the sensor noise.
        noise_sigma: sensor noise in 8-bit levels.
        fps: frame rate; frame ``i`` is at ``start_time + (i + 1) / fps``.
        jpeg_quality: of the stored images.
        workers: rendering processes (None: one per core).
        variant: the rig, glove, hand and scene (default :meth:`Variant.thesis`).
    """

    motion: Motion
    frames: int
    seed: int = 0
    noise_sigma: float = NOISE_SIGMA
    fps: float = 60.0
    jpeg_quality: int = JPEG_QUALITY
    start_time: float = START_TIME
    workers: int | None = None
    description: str = ""
    variant: Variant = field(default_factory=Variant.thesis)

    def __post_init__(self) -> None:
        if self.frames <= 0:
            raise SynthError(f"the number of frames must be positive, is {self.frames}")
        if not self.fps > 0:
            raise SynthError(f"fps must be positive, is {self.fps}")
        if not self.noise_sigma >= 0:
            raise SynthError(f"noise sigma must not be negative, is {self.noise_sigma}")


@dataclass
class RenderedFrameSet:
    """One frame set as the workers return it: JPEG bytes per camera and the truth."""

    index: int
    jpegs: dict[int, bytes]
    truth: FrameTruth


@dataclass
class SynthResult:
    """What was written."""

    session: Session
    truth: GroundTruth
    visible_markers: dict[int, int] = field(default_factory=dict)


# rendering (runs in the workers) ---------------------------------------------------------

_WORKER_RIGS: dict[RigSpec | None, Rig] = {}


def _worker_rig(variant: Variant) -> Rig:
    """The variant's rig, one per worker process (its ray caches kept for the next
    frame set; only the last variant's rig is kept)."""
    rig = _WORKER_RIGS.get(variant.rig)
    if rig is None:
        _WORKER_RIGS.clear()
        rig = _WORKER_RIGS[variant.rig] = variant_rig(variant)
    return rig


_BACKDROPS: dict[tuple[RigSpec | None, str, bytes], list[np.ndarray]] = {}


def _quad_bytes(quad: Quad) -> bytes:
    """Everything that makes ``quad`` look as it does, as bytes (a cache key)."""
    numbers = np.concatenate(
        [np.ravel(quad.quad2ref), quad.size, quad.albedo, quad.albedo_alt, [quad.square]]
    ).astype(np.float64)
    return numbers.tobytes() + quad.texture.value.encode()


def _backdrops(content: FrameContent, variant: Variant, rig: Rig) -> list[np.ndarray]:
    """The backdrop of ``content`` in each camera, rendered once per worker process."""
    key = (variant.rig, variant.lighting.value, b"".join(_quad_bytes(q) for q in content.backdrop))
    images = _BACKDROPS.get(key)
    if images is None:
        _BACKDROPS.clear()
        images = _BACKDROPS[key] = render_backdrop(
            list(content.backdrop), lighting_of(variant), rig, supersample=variant.supersample
        )
    return images


def _radius_px(view: MarkerVisibility, supersample: int) -> float:
    """Radius in pixels of the disc of ``view``'s unoccluded sub-samples."""
    return math.sqrt(view.unoccluded_samples / (supersample * supersample) / math.pi)


def _clean_in(rendering: Rendering) -> dict[MarkerId, bool]:
    """Which markers ``rendering``'s camera sees cleanly (see :mod:`ground_truth`)."""
    views = rendering.markers
    flags = clean_views(
        [v.color for v in views],
        np.array([v.centre_px for v in views]).reshape(-1, 2),
        np.array([_radius_px(v, rendering.supersample) for v in views]),
        np.array([v.visible_samples for v in views]),
        np.array([v.coverage for v in views]),
    )
    return {v.marker: bool(f) for v, f in zip(views, flags, strict=True)}


def frame_truth(  # noqa: PLR0917 (what one frame set's truth is made of)
    content: FrameContent,
    scene: Scene,
    renderings: list[Rendering],
    dims: HandDimensions,
    timestamp: float,
    hand: Handedness = Handedness.RIGHT,
) -> FrameTruth:
    """The ground truth of one rendered frame set (a left ``hand``: its joint centres are
    the mirrored skeleton's, its angles the pose's, which mean the same for either hand)."""
    truth = FrameTruth(index=content.index, timestamp=timestamp)
    by_camera = [{m.marker: m for m in r.markers} for r in renderings]
    clean = [_clean_in(r) for r in renderings]
    for sphere in scene.spheres:
        if sphere.marker is None:
            continue
        views = [cam[sphere.marker] for cam in by_camera]
        truth.markers.append(
            MarkerTruth(
                finger=sphere.marker.finger,
                joint=sphere.marker.joint,
                color=sphere.color,
                centre=np.asarray(sphere.centre, dtype=np.float64),
                radius=float(sphere.radius),
                pixel=np.array([v.centre_px for v in views]),
                coverage=np.array([v.coverage for v in views]),
                visible=np.array([v.visible for v in views]),
                radius_px=np.array(
                    [_radius_px(v, r.supersample) for v, r in zip(views, renderings, strict=True)]
                ),
                clean=np.array([c[sphere.marker] for c in clean]),
            )
        )
    if content.pose is not None:
        pose = content.pose
        skeleton = hand_skeleton(pose, dims, hand)
        truth.wrist_position = pose.wrist_position
        truth.forearm2ref = pose.forearm2ref
        truth.angles_deg = {d.label: math.degrees(a) for d, a in pose.as_dict().items()}
        truth.base2ref = skeleton.base2ref
        truth.joint_centres = {f"{f}.{j}": np.asarray(p) for (f, j), p in skeleton.named_centres().items()}
    if content.rod is not None:
        truth.objects["rod"] = {"centres": content.rod.centres.tolist(), "length": content.rod.length}
    if content.checkerboard is not None:
        board = content.checkerboard
        truth.objects["checkerboard"] = {
            "board2ref": board.board2ref.tolist(),
            "pairs": list(board.pairs),
            "pattern": list(board.pattern),
            "square": board.square,
        }
    if content.color_plate is not None:
        plate = content.color_plate
        truth.objects["color_plate"] = {
            "color": plate.color,
            "orientation": plate.orientation,
            "plate2ref": plate.plate2ref.tolist(),
        }
    return truth


def render_frame_set(
    content: FrameContent,
    options: SynthOptions,
    *,
    rig: Rig | None = None,
    dims: HandDimensions | None = None,
) -> RenderedFrameSet:
    """Render one frame set through the three cameras and encode it as the recorder would."""
    variant = options.variant
    rig = rig or _worker_rig(variant)
    dims = dims or variant.hand
    scene = content.scene(dims, variant.fixture, variant.handedness)
    scene.lighting = lighting_of(variant)
    backdrops = _backdrops(content, variant, rig) if content.backdrop else None
    renderings = render_rig(scene, rig, supersample=variant.supersample, backdrops=backdrops)
    sensor = SensorModel(noise_sigma=options.noise_sigma, jpeg_quality=options.jpeg_quality)
    jpegs: dict[int, bytes] = {}
    for rendering in renderings:
        rng = np.random.default_rng((options.seed, content.index, rendering.camera))
        bgr = capture_bgr(rendering.image, sensor=sensor, rng=rng)
        jpegs[rendering.camera] = encode_jpeg(bgr, options.jpeg_quality)
    timestamp = options.start_time + (content.index + 1) / options.fps
    return RenderedFrameSet(
        content.index, jpegs, frame_truth(content, scene, renderings, dims, timestamp, variant.handedness)
    )


def _render_task(task: tuple[FrameContent, SynthOptions]) -> RenderedFrameSet:
    return render_frame_set(task[0], task[1])


def _rendered(contents: list[FrameContent], options: SynthOptions) -> Iterator[RenderedFrameSet]:
    workers = options.workers if options.workers is not None else (os.cpu_count() or 1)
    if workers <= 1 or len(contents) < 4:
        rig = variant_rig(options.variant)
        for content in contents:
            yield render_frame_set(content, options, rig=rig)
        return
    with process_pool(workers) as pool:
        yield from pool.map(_render_task, [(c, options) for c in contents], chunksize=2)


# the session -----------------------------------------------------------------------------


def synthetic_calibration(rig: Rig, variant: Variant | None = None) -> CalibrationSet:
    """The calibration files a synthetic session carries: exactly the rendered rig, the
    rendered hand and glove, the thresholds of the glove's colours under its lighting."""
    variant = variant or Variant.thesis()
    return CalibrationSet(
        hand_dimensions=variant_dimensions(variant),
        color_thresholds=glove_color_thresholds(lighting_of(variant)),
        stereo={1: rig.stereo_pair(1), 2: rig.stereo_pair(2)},
    )


def synthesize_session(
    path: Path, options: SynthOptions, *, progress: ProgressCallback | None = None
) -> SynthResult:
    """Render ``options.motion`` and write it as a session at ``path`` with its truth.

    Raises:
        SessionExistsError: ``path`` exists and is not empty (checked before any work).
        SynthError: the options cannot be rendered.
    """
    path = Path(path)
    Session.check_new_folder(path)
    variant = options.variant
    rig = variant_rig(variant)
    contents = motion_frames(
        options.motion, options.frames, fps=options.fps, seed=options.seed, rig=rig, dims=variant.hand
    )
    contents = place_frames(contents, variant)
    description = options.description or (
        f"Synthetic {options.motion.value} motion, {options.frames} frame sets at {options.fps:g} fps, "
        f"seed {options.seed}, noise sigma {options.noise_sigma:g}"
        + ("" if variant.is_thesis else f"; variant {variant.name}: {variant.summary()}")
    )
    width, height = variant.image_size
    cameras = [
        replace(CameraDescription.default(c, device="synthetic", fps=options.fps), width=width, height=height)
        for c in (1, 2, 3)
    ]
    session = Session.create(
        path,
        synthetic_calibration(rig, variant),
        name=path.name,
        description=description,
        cameras=cameras,
        created=datetime.fromtimestamp(options.start_time, UTC),
    )
    truth = GroundTruth(
        motion=options.motion.value,
        seed=options.seed,
        noise_sigma=options.noise_sigma,
        fps=options.fps,
        jpeg_quality=options.jpeg_quality,
        variant=None if variant.is_thesis else variant.describe(),
    )
    visible = {1: 0, 2: 0, 3: 0}
    for done, rendered in enumerate(_rendered(contents, options), start=1):
        name = frame_file_name(rendered.index)
        for camera_id, data in rendered.jpegs.items():
            (session.camera_folder(camera_id) / name).write_bytes(data)
            session.frames[camera_id].frames.append(
                FrameRecord(rendered.index, name, rendered.truth.timestamp, sequence=rendered.index)
            )
        for marker in rendered.truth.markers:
            for camera_id in (1, 2, 3):
                visible[camera_id] += int(marker.visible[camera_id - 1])
        truth.frames.append(rendered.truth)
        if progress is not None:
            progress(done, len(contents))
    session.save()
    write_ground_truth(path / TRUTH_FILE, truth)
    return SynthResult(session=session, truth=truth, visible_markers=visible)
