"""The stateless stages of one frame set: decode and segment each camera's image,
then reconstruct the markers in 3D.

This runs in worker processes; its task names image files (never pixels), and its
result is small (blob counts and 3D points), so a frame set crosses the process
boundary cheaply. The stateful hand stage runs afterwards, in frame order.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from handle_app.core.errors import ImageError, ProcessingError
from handle_app.core.imaging.blobs import CameraDetections
from handle_app.core.imaging.decode import decode_jpeg, read_image_bytes
from handle_app.core.imaging.marker_sizes import MarkerSizes
from handle_app.core.imaging.segmentation import ImagingParameters, detect_markers
from handle_app.core.memory import reuse_freed_memory
from handle_app.core.pipeline.timing import Stage, StageTimes
from handle_app.core.session import CalibrationSet, Problem
from handle_app.core.session.calibration_index import PAIR_CAMERAS
from handle_app.core.session.images import check_image, parse_jpeg_header
from handle_app.core.stereo.parameters import StereoParameters
from handle_app.core.stereo.points import StereoResult
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.rig import CAMERAS, StereoRig
from handle_app.core.stereo.working_volume import WorkingVolume


@dataclass(frozen=True)
class ImageTask:
    """One frame set's images: camera -> (path, label such as ``cam_2/000002.jpg``); ``session``
    the folder they must not lead out of (through a link), if any."""

    index: int
    images: dict[int, tuple[str, str]]
    session: str | None = None


@dataclass
class FrameStageResult:
    """What the stateless stages made of one frame set."""

    index: int
    stereo: StereoResult
    markers_per_camera: dict[int, int] = field(default_factory=dict)
    problems: list[Problem] = field(default_factory=list)
    times: StageTimes = field(default_factory=StageTimes)
    detections: dict[int, CameraDetections] | None = None


@dataclass
class FrameStage:
    """The image and stereo stages, set up once per process.

    Every fact of the rig comes from the session: the stereo rig from the calibration,
    its working volume (the depth ranges) from the rig, each camera's marker sizes
    from its K, that volume and hand_dimensions.xml's marker diameters.

    ``keep_detections`` keeps each camera's detections and the stereo pairs' own points
    (``StereoResult.per_pair``) in the result, for evaluation; without it the result
    carries only what the hand stage reads, so it crosses the process boundary cheaply.
    """

    calibration: CalibrationSet
    parameters: ImagingParameters
    rig: StereoRig
    volume: WorkingVolume
    sizes: dict[int, MarkerSizes]
    stereo: StereoParameters = field(default_factory=StereoParameters)
    keep_detections: bool = False

    @classmethod
    def create(
        cls,
        calibration: CalibrationSet,
        parameters: ImagingParameters,
        *,
        stereo: StereoParameters | None = None,
        keep_detections: bool = False,
    ) -> FrameStage:
        """Build the stereo rig, its working volume and the cameras' marker sizes.

        Raises:
            ProcessingError: hand_dimensions.xml has no ``<markers>``.
            CalibrationError: the calibration gives no usable rig.
        """
        stereo = stereo or StereoParameters()
        markers = calibration.hand_dimensions.markers
        if markers is None:
            raise ProcessingError(
                "hand_dimensions.xml has no <markers>: processing needs the marker diameters"
            )
        rig = StereoRig.from_calibration(calibration)
        if stereo.depth_range_mm is not None:
            volume = WorkingVolume.stated(rig, stereo.depth_range_mm)
        else:
            volume = WorkingVolume.of_rig(rig, finger_marker_radius_mm=markers.finger_diameter / 2.0)
        sizes = {
            camera: MarkerSizes.of_camera(
                rig.view(camera).K,
                volume.camera_depths[camera],
                finger_diameter_mm=markers.finger_diameter,
                wrist_diameter_mm=markers.wrist_diameter,
                min_visible_share=parameters.min_visible_share,
                area_tolerance=parameters.area_tolerance,
            )
            for camera in CAMERAS
            if camera in volume.camera_depths
        }
        return cls(calibration, parameters, rig, volume, sizes, stereo, keep_detections)

    @property
    def marker_radii_mm(self) -> tuple[float, float]:
        """(finger, wrist) marker sphere radii, mm."""
        sizes = next(iter(self.sizes.values()))
        return (sizes.finger_radius_mm, sizes.wrist_radius_mm)

    def detect(self, image: np.ndarray, camera: int) -> CameraDetections:
        """The image stage on camera ``camera``'s (H, W, 3) BGR ``image``, with its marker sizes."""
        return detect_markers(
            image,
            self.calibration.color_thresholds,
            camera=camera,
            parameters=self.parameters,
            sizes=self.sizes.get(camera),
        )

    def reconstruct(self, detections: dict[int, CameraDetections]) -> StereoResult:
        """The stereo stage on one frame set's detections, with the rig's working volume
        and the marker sizes."""
        return reconstruct(
            detections,
            self.rig,
            parameters=self.stereo,
            volume=self.volume,
            marker_radii_mm=self.marker_radii_mm,
            pair_points=self.keep_detections,  # run_images drops them otherwise
        )

    def image_size(self, camera: int) -> tuple[int, int]:
        """(width, height) camera ``camera``'s images must have: its calibration's (the last
        pair it belongs to; ``Session.open`` checks that its pairs agree)."""
        pair = max(pair for pair, cameras in PAIR_CAMERAS.items() if camera in cameras)
        return self.calibration.stereo[pair].image_size

    def run(self, task: ImageTask) -> FrameStageResult:
        """Decode, segment and reconstruct ``task``; a bad image becomes a Problem."""
        times = StageTimes()
        problems: list[Problem] = []
        images: dict[int, np.ndarray] = {}
        for camera, (path, label) in sorted(task.images.items()):
            try:
                with times.measure(Stage.DECODE):
                    within = Path(task.session) if task.session is not None else None
                    data = read_image_bytes(Path(path), label=label, within=within)
                    width, height = self.image_size(camera)
                    check_image(
                        parse_jpeg_header(data, data, label=label), label=label, width=width, height=height
                    )
                    images[camera] = decode_jpeg(data, label=label)
            except ImageError as error:
                problems.append(Problem("image", str(error), camera=camera, file=label))
        return self.run_images(task.index, images, problems=problems, times=times)

    def run_images(
        self,
        index: int,
        images: Mapping[int, np.ndarray],
        *,
        problems: list[Problem] | None = None,
        times: StageTimes | None = None,
    ) -> FrameStageResult:
        """Segment and reconstruct frame set ``index`` from decoded images: camera -> (H, W, 3)
        uint8 BGR (a live frame set; :meth:`run` decodes the session's files first)."""
        times = times if times is not None else StageTimes()
        problems = problems if problems is not None else []
        detections: dict[int, CameraDetections] = {}
        for camera, image in sorted(images.items()):
            try:
                with times.measure(Stage.IMAGE):
                    detections[camera] = self.detect(image, camera)
            except cv2.error as error:
                # an OpenCV failure on one image is that camera's problem, never the run's end
                detections[camera] = CameraDetections(camera=camera)
                problems.append(
                    Problem(
                        "image",
                        f"frame set {index}, camera {camera}: the image stage failed in OpenCV "
                        f"({str(error).strip().splitlines()[-1]}); this camera's markers are left out "
                        "of this frame set; please report the image",
                        camera=camera,
                    )
                )
        with times.measure(Stage.STEREO):
            stereo = self.reconstruct(detections)
        if not self.keep_detections:  # the hand stage needs the merged points only
            stereo = StereoResult(points=stereo.points, ambiguous=stereo.ambiguous)
        return FrameStageResult(
            index=index,
            stereo=stereo,
            markers_per_camera={c: d.count() for c, d in detections.items()},
            problems=problems,
            times=times,
            detections=detections if self.keep_detections else None,
        )


# worker process state ----------------------------------------------------------------

_STAGE: FrameStage | None = None


def init_worker(
    calibration: CalibrationSet, parameters: ImagingParameters, stereo: StereoParameters | None = None
) -> None:
    """Worker initializer: set the stages up once, one OpenCV thread per worker, freed
    image buffers reused (:func:`~handle_app.core.memory.reuse_freed_memory`)."""
    global _STAGE  # noqa: PLW0603  (per-process state of a worker)
    cv2.setNumThreads(1)
    reuse_freed_memory()
    _STAGE = FrameStage.create(calibration, parameters, stereo=stereo)


def run_in_worker(task: ImageTask) -> FrameStageResult:
    """Run the frame stage set up by :func:`init_worker`."""
    if _STAGE is None:
        raise RuntimeError("init_worker was not called in this process")
    return _STAGE.run(task)


def run_chunk_in_worker(tasks: list[ImageTask]) -> list[FrameStageResult]:
    """Run :func:`run_in_worker` on each of ``tasks`` (one pool task for several frame sets)."""
    return [run_in_worker(task) for task in tasks]
