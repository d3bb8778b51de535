"""A frame set's images prepared for display off the GUI thread, cached and prefetched.

Preparing an image for the screen is decoding the JPEG (at half size when the view
shows it at half size or smaller: the core's ``read_image(..., reduction=2)``,
libjpeg's DCT scaling), rectifying it for the pairs view (tables from
:mod:`handle_app.core.stereo.rectification_maps`, made once per camera and size)
and converting it to a ``QImage`` in the format Qt paints fastest. A
:class:`FrameImageLoader` does that on worker threads:

- :meth:`FrameImageLoader.request` answers at once from an LRU bounded in MB (a
  10,000-frame session stays flat), else starts the job and ``ready`` hands the
  images back by signal;
- the newest request wins: when the user has moved on, a finished job's images
  are kept in the cache but never emitted, and queued jobs no longer wanted are
  dropped;
- each request prefetches its neighbours, mostly in the direction of scrubbing.

Overlays stay in full-size pixel coordinates: a reduced image covers the same
extent (see :mod:`~handle_app.core.stereo.rectification_maps`).
"""

from __future__ import annotations

import contextlib
import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import cv2
import numpy as np
from PySide6.QtCore import QCoreApplication, QObject, Signal
from PySide6.QtGui import QImage

from handle_app.core.errors import HandleError, ImageError
from handle_app.core.imaging.decode import read_image
from handle_app.core.session import FrameSet, Session
from handle_app.core.stereo.projection import RectifiedPairView
from handle_app.core.stereo.rectification import Side
from handle_app.core.stereo.rectification_maps import RectificationMaps
from handle_app.gui.session_model import MB, BoundedLru, SessionModel

DISPLAY_CACHE_MB = 512.0
"""Prepared images kept: a 60-frame session's cameras at full size are 221 MB, at half 55 MB."""
PREFETCH_AHEAD = 8
"""Frame sets prepared ahead of the current one in the direction of scrubbing."""
PREFETCH_BEHIND = 2
"""And behind it."""
WORKERS = 2
CAMERAS = (1, 2, 3)
PAIRS = ((1, Side.LEFT), (1, Side.RIGHT), (2, Side.LEFT), (2, Side.RIGHT))
DEFAULT_EXTENT = (640, 480)

ImageKey = int | tuple[int, Side]
"""A camera number (camera images) or (pair, side) (rectified images)."""


class ImageSet(Enum):
    """Which images a view shows."""

    CAMERAS = "cameras"
    PAIRS = "pairs"

    @property
    def keys(self) -> tuple[ImageKey, ...]:
        """The images of the set, in display order."""
        return CAMERAS if self is ImageSet.CAMERAS else PAIRS


@dataclass(frozen=True)
class ImageRequest:
    """Frame set ``frame``'s ``image_set`` decoded at ``1 / reduction`` of the recorded size."""

    frame: int
    image_set: ImageSet
    reduction: int = 1


@dataclass(frozen=True, eq=False)
class DisplayImage:
    """One image ready to paint, or why there is none.

    Attributes:
        image: the picture (``Format_RGB32``), or None. problem: why not.
        extent: (width, height) of the recorded image the picture covers; overlays
            are in these pixels whatever the picture's own size.
    """

    image: QImage | None
    problem: str | None = None
    extent: tuple[int, int] = DEFAULT_EXTENT

    @property
    def nbytes(self) -> int:
        """Memory held by the picture."""
        return int(self.image.sizeInBytes()) if self.image is not None else 0


@dataclass(frozen=True, eq=False)
class FrameImages:
    """A frame set's images for one :class:`ImageRequest`."""

    request: ImageRequest
    images: dict[ImageKey, DisplayImage] = field(default_factory=dict)

    @property
    def frame(self) -> int:
        """The frame set."""
        return self.request.frame

    @property
    def nbytes(self) -> int:
        """Memory held by the pictures."""
        return sum(image.nbytes for image in self.images.values())

    @property
    def problems(self) -> list[str]:
        """What went wrong with any of the images."""
        return [image.problem for image in self.images.values() if image.problem]


def to_qimage(bgr: np.ndarray) -> QImage:
    """(H, W, 3) uint8 BGR to a ``Format_RGB32`` QImage that owns its pixels."""
    bgra = cv2.cvtColor(bgr, cv2.COLOR_BGR2BGRA)  # little-endian 0xAARRGGBB: Qt's RGB32
    height, width = bgra.shape[:2]
    return QImage(bgra.data, width, height, int(bgra.strides[0]), QImage.Format.Format_RGB32).copy()


class DisplayGeometry:
    """The session's image sizes and pair rectifications, with their tables made once (thread-safe).

    Attributes:
        extents: camera -> (width, height) of its calibrated images.
        views: pair -> its display rectification, or why it cannot be rectified.
    """

    def __init__(
        self, extents: dict[int, tuple[int, int]], views: dict[int, RectifiedPairView | str]
    ) -> None:
        self.extents = extents
        self.views = views
        self._maps: dict[tuple[int, Side, int], RectificationMaps] = {}
        self._lock = threading.Lock()

    @classmethod
    def of_model(cls, model: SessionModel) -> DisplayGeometry:
        """The geometry of ``model``'s open session."""
        extents = {camera: projection.image_size for camera, projection in model.projections.items()}
        return cls(extents, {pair: model.rectified_pair(pair) for pair in (1, 2)})

    def maps(self, pair: int, side: Side, reduction: int) -> RectificationMaps | str:
        """The tables, or why pair ``pair`` cannot be rectified."""
        view = self.views.get(pair, f"the session has no stereo pair {pair}")
        if isinstance(view, str):
            return view
        key = (pair, side, reduction)
        with self._lock:
            if key not in self._maps:
                self._maps[key] = RectificationMaps.from_geometry(view.geometry, side, reduction=reduction)
            return self._maps[key]


def _decode_camera(session: Session, frame_set: FrameSet, camera: int, reduction: int) -> np.ndarray | str:
    frame = frame_set.index
    record = frame_set.frames.get(camera)
    if record is None:
        return f"camera {camera} has no frame {frame}"
    label = session.image_label(camera, record)
    try:
        return read_image(Path(session.image_path(camera, record)), label=label, reduction=reduction)
    except ImageError as exc:
        return str(exc)


def prepare_frame_images(
    request: ImageRequest,
    *,
    session: Session,
    frame_set: FrameSet,
    geometry: DisplayGeometry,
    abandoned: Callable[[], bool] = lambda: False,
) -> FrameImages | None:
    """Decode (and for pairs rectify) ``request``'s images of ``frame_set``; failures become
    per-image problems. None when ``abandoned()`` turned true (checked between images)."""
    decoded: dict[int, np.ndarray | str] = {}

    def camera_image(camera: int) -> np.ndarray | str:
        if camera not in decoded:
            decoded[camera] = _decode_camera(session, frame_set, camera, request.reduction)
        return decoded[camera]

    images: dict[ImageKey, DisplayImage] = {}
    for key in request.image_set.keys:
        if abandoned():
            return None
        if isinstance(key, int):
            extent = geometry.extents.get(key, DEFAULT_EXTENT)
            image = camera_image(key)
        else:
            pair, side = key
            maps = geometry.maps(pair, side, request.reduction)
            if isinstance(maps, str):
                images[key] = DisplayImage(None, maps)
                continue
            view = geometry.views[pair]
            assert isinstance(view, RectifiedPairView)
            extent = view.geometry.image_size
            camera = view.camera(side)
            image = camera_image(camera)
            if not isinstance(image, str):
                try:
                    image = maps.apply(image, label=f"camera {camera}, frame set {request.frame}")
                except ImageError as exc:
                    image = str(exc)
        if isinstance(image, str):
            images[key] = DisplayImage(None, image, extent)
        else:
            images[key] = DisplayImage(to_qimage(image), None, extent)
    return FrameImages(request, images)


def _prepare_or_explain(
    request: ImageRequest,
    *,
    session: Session,
    frame_set: FrameSet,
    geometry: DisplayGeometry,
    abandoned: Callable[[], bool],
) -> FrameImages | None:
    """:func:`prepare_frame_images`; an error becomes every image's problem (a bug is printed too)."""
    try:
        return prepare_frame_images(
            request, session=session, frame_set=frame_set, geometry=geometry, abandoned=abandoned
        )
    except HandleError as exc:
        problem = str(exc)
    except Exception as exc:  # a bug: say so in the view rather than wait forever
        traceback.print_exception(exc)
        problem = f"internal error preparing frame set {request.frame}: {type(exc).__name__}: {exc}"
    return FrameImages(request, {key: DisplayImage(None, problem) for key in request.image_set.keys})


class _Relay(QObject):
    """Lives on the GUI thread; a worker's emit reaches it as a queued call."""

    finished = Signal(object, object)  # (generation, Future)


class FrameImageLoader(QObject):
    """Prepares frame sets' images on worker threads for one view; the newest request wins.

    ``ready(FrameImages)`` is emitted (on the GUI thread) only for the current
    request, when its job finishes; what :meth:`request` answered at once is not
    emitted again.
    """

    ready = Signal(object)

    def __init__(
        self,
        model: SessionModel,
        parent: QObject | None = None,
        *,
        cache_mb: float = DISPLAY_CACHE_MB,
        prefetch_ahead: int = PREFETCH_AHEAD,
        prefetch_behind: int = PREFETCH_BEHIND,
        workers: int = WORKERS,
    ) -> None:
        super().__init__(parent)
        self.model = model
        self.prefetch_ahead = prefetch_ahead
        self.prefetch_behind = prefetch_behind
        self.cache: BoundedLru[ImageRequest, FrameImages] = BoundedLru(
            cache_mb * MB, size_of=lambda images: images.nbytes
        )
        self._executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="frame-images")
        self._relay = _Relay(self)
        self._relay.finished.connect(self._on_finished)
        self._jobs: dict[ImageRequest, tuple[Future[FrameImages | None], threading.Event]] = {}
        self._current: ImageRequest | None = None
        self._direction = 1
        self._generation = 0
        self._geometry: DisplayGeometry | None = None
        self._closed = False
        model.session_changed.connect(self.clear)
        app = QCoreApplication.instance()
        if app is not None:
            app.aboutToQuit.connect(self.shutdown)

    @property
    def current(self) -> ImageRequest | None:
        """The newest request."""
        return self._current

    @property
    def pending(self) -> list[ImageRequest]:
        """Requests queued or being prepared."""
        return list(self._jobs)

    def clear(self) -> None:
        """Forget the cache and every job (another session was opened)."""
        self._generation += 1
        for job, abandon in self._jobs.values():
            abandon.set()
            job.cancel()
        self._jobs.clear()
        self.cache.clear()
        self._geometry = None
        self._current = None

    def shutdown(self) -> None:
        """Stop the workers (queued jobs are dropped); later requests answer from the cache only."""
        self.clear()
        self._closed = True
        self._executor.shutdown(wait=True, cancel_futures=True)

    def cached(self, request: ImageRequest) -> FrameImages | None:
        """``request``'s images if they are prepared."""
        return self.cache.get(request)

    def cached_any(self, frame: int, image_set: ImageSet) -> FrameImages | None:
        """Frame set ``frame``'s ``image_set`` at any reduction held (a placeholder while loading)."""
        for key in reversed(self.cache.keys()):
            if key.frame == frame and key.image_set is image_set:
                return self.cache.get(key)
        return None

    def request(self, request: ImageRequest) -> FrameImages | None:
        """Make ``request`` the current one: its images now if cached, else None and ``ready`` later.

        Jobs queued for other frame sets are dropped. The neighbours of its frame set
        are prefetched once its own images are there (until then the workers prepare
        nothing else, so the current frame set comes first even on a busy machine).
        """
        previous = self._current
        if previous is not None and previous.frame != request.frame:
            self._direction = 1 if request.frame > previous.frame else -1
        self._current = request
        images = self.cache.get(request)
        self._schedule(request)
        return images

    # jobs --------------------------------------------------------------------
    def _wanted(self, request: ImageRequest) -> list[ImageRequest]:
        frames = self.model.frames
        if request.frame not in frames:
            return []
        position = frames.index(request.frame)
        d = self._direction
        offsets = [d * k for k in range(1, self.prefetch_ahead + 1)]
        offsets += [-d * k for k in range(1, self.prefetch_behind + 1)]
        wanted = []
        for offset in offsets:
            if 0 <= position + offset < len(frames):
                wanted.append(ImageRequest(frames[position + offset], request.image_set, request.reduction))
        return wanted

    def _schedule(self, request: ImageRequest) -> None:
        session = self.model.session
        if session is None or self._closed:
            return
        neighbours = self._wanted(request)
        # a request not prepared yet goes alone; its neighbours once it is done (see _on_finished)
        wanted = [w for w in neighbours if w not in self.cache] if request in self.cache else [request]
        # drop what is queued; a running job for neither it nor a neighbour stops at its next image
        keep = {request, *neighbours}
        for key, (job, abandon) in list(self._jobs.items()):
            if job.cancel():
                del self._jobs[key]
            elif key not in keep:
                abandon.set()
                del self._jobs[key]
        if self._geometry is None:
            self._geometry = DisplayGeometry.of_model(self.model)
        geometry, generation = self._geometry, self._generation
        for key in wanted:
            if key in self._jobs:
                continue
            frame_set = self.model.frame_set(key.frame)
            if frame_set is None:
                continue
            abandon = threading.Event()
            job = self._executor.submit(
                _prepare_or_explain,
                key,
                session=session,
                frame_set=frame_set,
                geometry=geometry,
                abandoned=abandon.is_set,
            )
            self._jobs[key] = (job, abandon)
            job.add_done_callback(self._relay_from_worker(generation))

    def _relay_from_worker(self, generation: int) -> Callable[[Future[FrameImages | None]], None]:
        relay = self._relay

        def hand_back(job: Future[FrameImages | None]) -> None:  # on the worker thread
            with contextlib.suppress(RuntimeError):  # the view is gone (window closed): nobody waits
                relay.finished.emit(generation, job)

        return hand_back

    def _on_finished(self, generation: int, job: Future[FrameImages | None]) -> None:
        if generation != self._generation or job.cancelled():
            return
        images = job.result()
        if images is None:  # abandoned
            return
        if self._jobs.get(images.request, (None,))[0] is job:
            del self._jobs[images.request]
        self.cache.put(images.request, images)
        if images.request == self._current:
            self._schedule(images.request)  # now the neighbours
            self.ready.emit(images)
