"""What the synthetic rig films: the thesis's recorded motions and calibration objects.

Hand motions (thesis A.3, 6.3) are scripts of key poses joined by minimum-jerk
(``10 s^3 - 15 s^4 + 6 s^5``) blends of the 26 DOF, all within the joint limits of
tables 4.4-4.6; the hand is 600-700 mm in front of camera 2, fingers up, the back of
the hand (with the markers, 5.1.3) towards the cameras, the thumb on the left:

- ``wrist`` (session_1): the hand moves about the working volume while the wrist
  flexes, extends and deviates;
- ``tip-to-tip`` (session_2, 6.3.1): seven tip-to-tip grasps of thumb and index finger
  (fingertip centres about 12 mm apart when closed, as table 6.13 measured);
- ``finger-flex`` (session_3): each of the five fingers flexes and extends in turn;
- ``object-rotation`` (session_4, 6.3.2): seven times the thumb and index grip a small
  black object (a 40 mm octagon in the thesis, a black ball here) and roll it about
  30 degrees (the thesis's 60 is beyond what this model's two fingertips can follow
  within the 15 degree MCP abduction of table 4.4), release and return;
- ``fist``: three closings to a fist and back, heavy self-occlusion on purpose.

Calibration objects:

- ``rod`` (6.2.2): the 100 mm test object, two 15 mm yellow spheres (the wrist
  fixture's size and colour, so the pipeline finds them as big yellow markers) 100 mm
  apart centre to centre on a thin black rod with a handle, moved from 400 to 850 mm
  depth and back;
- ``checkerboard``: a 9 x 6 inner-corner board of 25 mm squares with a white margin,
  one pose per frame, each meant for stereo pair 1, pair 2 or both
  (:class:`CheckerboardView`), fully inside the views of its cameras;
- ``color-plates`` (5.2.4): for each glove colour a 300 mm plate of that albedo at five
  orientations, covering the central 50 x 50 pixels of all three cameras.

Timing. A motion never runs faster than its nominal script: given more frames than
the script's nominal length at ``fps``, the script is slowed to fill them exactly;
given fewer, the first ``n_frames`` of the nominal-speed script are returned. Views of
``checkerboard`` and ``color-plates`` are independent frames (25 colour-plate frames
make one full set; more repeat it). Everything is deterministic for a given ``seed``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from handle_app.core.errors import SynthError
from handle_app.core.hand.anatomy import FINGERS, Finger, Handedness
from handle_app.core.hand.limits import THESIS_LIMITS, Dof, DofKind, dof
from handle_app.core.hand.pose import (
    FINGERS_UP_FOREARM2REF,
    HandPose,
    interpolate,
    rotation_x,
    rotation_y,
    rotation_z,
)
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.glove import (
    DEFAULT_FIXTURE,
    GLOVE_ALBEDO,
    GLOVE_COLORS,
    WRIST_COLOR,
    Fixture,
    glove_scene,
)
from handle_app.core.synth.rig import Rig, thesis_rig
from handle_app.core.synth.scene import Box, Capsule, Quad, QuadTexture, Scene, Sphere
from handle_app.core.synth.skeleton import hand_skeleton

SceneObject = Sphere | Capsule | Box | Quad

F, A = DofKind.FLEXION, DofKind.ABDUCTION


class Motion(StrEnum):
    """The recordable motions; values are the names used on the command line."""

    WRIST = "wrist"
    TIP_TO_TIP = "tip-to-tip"
    FINGER_FLEX = "finger-flex"
    OBJECT_ROTATION = "object-rotation"
    FIST = "fist"
    ROD = "rod"
    CHECKERBOARD = "checkerboard"
    COLOR_PLATES = "color-plates"

    @classmethod
    def parse(cls, name: str | Motion) -> Motion:
        """The motion called ``name``; SynthError naming the valid ones otherwise."""
        if isinstance(name, Motion):
            return name
        try:
            return cls(name)
        except ValueError:
            valid = ", ".join(m.value for m in cls)
            raise SynthError(f"there is no motion '{name}'; motions are {valid}") from None


HAND_MOTIONS = frozenset(
    {Motion.WRIST, Motion.TIP_TO_TIP, Motion.FINGER_FLEX, Motion.OBJECT_ROTATION, Motion.FIST}
)

# ground truth of the calibration objects -----------------------------------------------

ROD_LENGTH = 100.0
"""mm between the centres of the rod's two spheres (thesis 6.2.2)."""
ROD_SPHERE_RADIUS = 7.5
ROD_RADIUS = 2.5
ROD_DEPTHS = (400.0, 850.0)
BOARD_PATTERN = (9, 6)
"""Inner corners (columns, rows) of the checkerboard."""
BOARD_SQUARE = 25.0
BOARD_MARGIN = 25.0
BOARD_MIN_PIXEL_MARGIN = 15.0
"""Every corner of the board's white margin projects at least this far inside the image
of each camera the view is meant for."""
PLATE_SIZE = 300.0
PLATE_ORIENTATIONS = 5
COLOR_ROI = 50
"""Side in pixels of the image-centre region a colour plate must cover (thesis 5.2.4)."""
WHITE = np.array([0.85, 0.85, 0.85])
BLACK = np.array([0.02, 0.02, 0.02])


@dataclass(frozen=True, eq=False)
class RodTruth:
    """Where the rod's spheres are: ``centres`` (2, 3) mm, reference frame."""

    centres: np.ndarray

    @property
    def length(self) -> float:
        """Distance between the sphere centres, mm (100)."""
        return float(np.linalg.norm(self.centres[1] - self.centres[0]))


@dataclass(frozen=True, eq=False)
class CheckerboardView:
    """One checkerboard pose and the stereo pair(s) it is for.

    Attributes:
        board2ref: (4, 4) board frame to reference frame. The board frame has its
            origin at the first inner corner, X along the rows of ``pattern[0]`` inner
            corners, Y along the columns, Z = X x Y pointing away from the cameras.
        pairs: stereo pairs the view is meant for: (1,), (2,) or (1, 2).
        pattern: inner corners (columns, rows).
        square: square side, mm.
        margin: white margin around the squares, mm.
    """

    board2ref: np.ndarray
    pairs: tuple[int, ...]
    pattern: tuple[int, int] = BOARD_PATTERN
    square: float = BOARD_SQUARE
    margin: float = BOARD_MARGIN

    @property
    def cameras(self) -> tuple[int, ...]:
        """The cameras that see the whole board: those of :attr:`pairs`."""
        return tuple(sorted({c for p in self.pairs for c in (p, p + 1)}))

    def object_points(self) -> np.ndarray:
        """(columns*rows, 3) inner corners in the board frame, row by row (OpenCV order)."""
        cols, rows = self.pattern
        j, i = np.mgrid[0:rows, 0:cols]
        return np.stack([i.ravel() * self.square, j.ravel() * self.square, np.zeros(i.size)], axis=-1)

    def corners_ref(self) -> np.ndarray:
        """(columns*rows, 3) inner corners in the reference frame, mm."""
        return self.object_points() @ self.board2ref[:3, :3].T + self.board2ref[:3, 3]

    def outline_board(self) -> np.ndarray:
        """(4, 3) corners of the white margin in the board frame."""
        cols, rows = self.pattern
        lo = -self.square - self.margin
        hx, hy = cols * self.square + self.margin, rows * self.square + self.margin
        return np.array([[lo, lo, 0.0], [hx, lo, 0.0], [hx, hy, 0.0], [lo, hy, 0.0]])

    def quads(self) -> list[Quad]:
        """The board: a checkered quad of (columns+1) x (rows+1) squares, the outer
        ones black, on a white backing quad 1 mm behind it that forms the margin."""
        cols, rows = self.pattern
        s, m = self.square, self.margin
        squares = np.eye(4)
        squares[:3, 3] = (-s, -s, 0.0)
        backing = np.eye(4)
        backing[:3, 3] = (-s - m, -s - m, 1.0)
        return [
            Quad(
                self.board2ref @ squares,
                ((cols + 1) * s, (rows + 1) * s),
                BLACK.copy(),
                QuadTexture.CHECKERBOARD,
                s,
                WHITE.copy(),
            ),
            Quad(self.board2ref @ backing, ((cols + 1) * s + 2 * m, (rows + 1) * s + 2 * m), WHITE.copy()),
        ]


@dataclass(frozen=True, eq=False)
class ColorPlateView:
    """A colour sample plate (thesis 5.1.3, 5.2.4).

    Attributes:
        color: glove colour name (:data:`GLOVE_COLORS`).
        orientation: 0 .. 4, which of the five orientations.
        plate2ref: (4, 4) plate frame: the plate spans 0..size in X and Y, centred on
            the rig's convergence point.
        size: side of the square plate, mm.
        cameras: cameras whose central ROI the plate covers (all three).
    """

    color: str
    orientation: int
    plate2ref: np.ndarray
    size: float = PLATE_SIZE
    cameras: tuple[int, ...] = (1, 2, 3)

    def quad(self) -> Quad:
        """The plate as a uniform quad."""
        return Quad(self.plate2ref, (self.size, self.size), GLOVE_COLORS[self.color].albedo.copy())


@dataclass(frozen=True, eq=False)
class FrameContent:
    """What one frame set shows.

    Attributes:
        index: frame index from 0.
        time: seconds since frame 0.
        pose: the gloved hand's pose (hand motions), else None.
        objects: further scene objects (the object of ``object-rotation``, the rod, the
            board, the plate), reference frame.
        rod, checkerboard, color_plate: ground truth of the calibration objects.
        backdrop: quads far behind everything (a wall), the same in every frame set:
            rendered once per camera (:func:`~handle_app.core.synth.render.render_backdrop`).
    """

    index: int
    time: float
    pose: HandPose | None = None
    objects: tuple[SceneObject, ...] = ()
    backdrop: tuple[Quad, ...] = ()
    rod: RodTruth | None = None
    checkerboard: CheckerboardView | None = None
    color_plate: ColorPlateView | None = None

    def scene(
        self,
        dims: HandDimensions | None = None,
        fixture: Fixture = DEFAULT_FIXTURE,
        hand: Handedness = Handedness.RIGHT,
    ) -> Scene:
        """The renderable scene: the glove of ``pose`` (a right or left ``hand`` of
        ``dims``, default the thesis subject's, wearing ``fixture``) plus :attr:`objects`."""
        if self.pose is not None:
            dims = dims if dims is not None else HandDimensions.thesis()
            scene = glove_scene(hand_skeleton(self.pose, dims, hand), dims, fixture.worn_on(hand))
        else:
            scene = Scene()
        for obj in self.objects:
            if isinstance(obj, Sphere):
                scene.spheres.append(obj)
            elif isinstance(obj, Capsule):
                scene.capsules.append(obj)
            elif isinstance(obj, Box):
                scene.boxes.append(obj)
            else:
                scene.quads.append(obj)
        return scene


# key poses -----------------------------------------------------------------------------


def _deg(values: dict[Dof, float]) -> dict[Dof, float]:
    return {k: float(np.radians(v)) for k, v in values.items()}


def _finger_curl(finger: Finger, mcp: float, pip: float, dip: float | None = None) -> dict[Dof, float]:
    """Degrees of a finger's flexion; DIP = 2/3 PIP (thesis eq. 4.1) unless given."""
    return {
        dof(finger, "mcp"): mcp,
        dof(finger, "pip"): pip,
        dof(finger, "dip"): (2.0 / 3.0) * pip if dip is None else dip,
    }


RELAXED = _deg(
    {
        **_finger_curl(Finger.INDEX, 5.0, 8.0),
        **_finger_curl(Finger.MIDDLE, 6.0, 10.0),
        **_finger_curl(Finger.RING, 7.0, 12.0),
        **_finger_curl(Finger.LITTLE, 8.0, 14.0),
        dof(Finger.THUMB, "mcp"): 12.0,
        dof(Finger.THUMB, "ip"): 8.0,
    }
)
"""A relaxed open hand, degrees converted: the start of the grasping motions."""

TIP_GRIP = _deg(
    {
        dof(Finger.THUMB, "cmc", F): 0.8,
        dof(Finger.THUMB, "cmc", A): 0.2,
        dof(Finger.THUMB, "mcp", F): 28.0,
        dof(Finger.THUMB, "mcp", A): -0.2,
        dof(Finger.THUMB, "ip", F): 28.6,
        dof(Finger.INDEX, "mcp", A): -1.7,
        **_finger_curl(Finger.INDEX, 24.3, 53.7),
    }
)
"""Thumb and index tips touching (fingertip centres about 12 mm apart), found by a
numerical search over the thesis hand; checked in the tests."""

OBJECT_GRIP = _deg(
    {
        dof(Finger.THUMB, "cmc", F): -0.9,
        dof(Finger.THUMB, "cmc", A): 1.1,
        dof(Finger.THUMB, "mcp", F): 27.1,
        dof(Finger.THUMB, "mcp", A): 0.3,
        dof(Finger.THUMB, "ip", F): 25.7,
        **_finger_curl(Finger.INDEX, 41.9, 76.0),
    }
)
"""Thumb and index holding a ~40 mm object (tip centres about 48 mm apart)."""

OBJECT_ROLLED = _deg(
    {
        dof(Finger.THUMB, "cmc", F): -8.1,
        dof(Finger.THUMB, "cmc", A): 10.1,
        dof(Finger.THUMB, "mcp", F): 31.3,
        dof(Finger.THUMB, "mcp", A): 12.0,
        dof(Finger.THUMB, "ip", F): 46.3,
        dof(Finger.INDEX, "mcp", A): -12.0,
        **_finger_curl(Finger.INDEX, 41.9, 75.6),
    }
)
"""The grip after rolling the object 30 degrees about the normal of its plane: both
tips still 24 mm from the object's centre (numerical search, checked in the tests)."""

OBJECT_APPROACH = {
    **OBJECT_GRIP,
    dof(Finger.INDEX, "mcp"): OBJECT_GRIP[dof(Finger.INDEX, "mcp")] + np.radians(15.0),
    dof(Finger.THUMB, "mcp"): OBJECT_GRIP[dof(Finger.THUMB, "mcp")] - np.radians(20.0),
    dof(Finger.THUMB, "ip"): OBJECT_GRIP[dof(Finger.THUMB, "ip")] - np.radians(25.0),
}
"""The grip opened (index MCP further flexed, thumb MCP and IP extended) so that the
tips leave and approach the object from outside (searched, checked in the tests)."""

FIST = _deg(
    {
        dof(None, "ru", F): 10.0,
        **_finger_curl(Finger.INDEX, 82.0, 100.0, 60.0),
        **_finger_curl(Finger.MIDDLE, 85.0, 102.0, 62.0),
        **_finger_curl(Finger.RING, 86.0, 104.0, 62.0),
        **_finger_curl(Finger.LITTLE, 88.0, 104.0, 60.0),
        dof(Finger.THUMB, "cmc", F): 15.0,
        dof(Finger.THUMB, "cmc", A): -5.0,
        dof(Finger.THUMB, "mcp", F): 45.0,
        dof(Finger.THUMB, "ip", F): 40.0,
    }
)

FINGER_FLEXED: dict[Finger, dict[Dof, float]] = {
    Finger.THUMB: _deg(
        {
            dof(Finger.THUMB, "cmc", F): 15.0,
            dof(Finger.THUMB, "mcp", F): 50.0,
            dof(Finger.THUMB, "ip", F): 50.0,
        }
    ),
    **{f: _deg(_finger_curl(f, 70.0, 90.0)) for f in FINGERS[1:]},
}


def _jitter(values: dict[Dof, float], rng: np.random.Generator, scale: float) -> dict[Dof, float]:
    """Each angle scaled by a random factor 1 +- ``scale``."""
    return {k: v * (1.0 + scale * float(rng.uniform(-1.0, 1.0))) for k, v in values.items()}


# scripts -------------------------------------------------------------------------------


def minimum_jerk(s: np.ndarray | float) -> np.ndarray:
    """The minimum-jerk blend ``10 s^3 - 15 s^4 + 6 s^5`` of ``s`` clipped to 0..1."""
    s = np.clip(np.asarray(s, dtype=np.float64), 0.0, 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


@dataclass
class _Script:
    """Key poses joined by minimum-jerk blends: ``segments`` of (seconds, target)."""

    start: HandPose
    segments: list[tuple[float, HandPose]] = field(default_factory=list)

    @property
    def last(self) -> HandPose:
        return self.segments[-1][1] if self.segments else self.start

    @property
    def duration(self) -> float:
        return sum(d for d, _ in self.segments)

    def to(self, seconds: float, target: HandPose) -> None:
        self.segments.append((seconds, target))

    def hold(self, seconds: float) -> None:
        self.segments.append((seconds, self.last))

    def at(self, t: float) -> HandPose:
        pose = self.start
        for seconds, target in self.segments:
            if t < seconds:
                return interpolate(pose, target, float(minimum_jerk(t / seconds)))
            t -= seconds
            pose = target
        return pose


def _placement(rng: np.random.Generator) -> HandPose:
    """The rest pose placed in front of camera 2 with a little random tilt."""
    tilt = rotation_x(np.radians(rng.uniform(-6.0, 6.0))) @ rotation_y(np.radians(rng.uniform(-8.0, 8.0)))
    position = np.array(
        [20.0 + rng.uniform(-10, 10), 75.0 + rng.uniform(-10, 10), 640.0 + rng.uniform(-20, 20)]
    )
    return HandPose.rest(wrist_position=position, forearm2ref=tilt @ FINGERS_UP_FOREARM2REF)


def _with(pose: HandPose, angles: dict[Dof, float]) -> HandPose:
    """``pose`` with ``angles`` set (others as in the rest pose), clipped to the limits."""
    return (
        HandPose.rest(wrist_position=pose.wrist_position, forearm2ref=pose.forearm2ref)
        .replace(angles)
        .clipped(THESIS_LIMITS)
    )


def _wrist_script(rng: np.random.Generator) -> _Script:
    home = _placement(rng)
    script = _Script(home)
    script.hold(0.3)
    for k in range(10):
        position = home.wrist_position + np.array(
            [rng.uniform(-45, 45), rng.uniform(-25, 25), rng.uniform(-40, 40)]
        )
        tilt = rotation_z(np.radians(rng.uniform(-10, 10))) @ rotation_x(np.radians(rng.uniform(-8, 8)))
        flexion = rng.uniform(10, 40) if k % 2 == 0 else -rng.uniform(10, 40)
        angles = {
            **RELAXED,
            dof(None, "ru", F): np.radians(flexion),
            dof(None, "ru", A): np.radians(rng.uniform(-15, 15)),
        }
        target = _with(home, angles).replace(wrist_position=position, forearm2ref=tilt @ home.forearm2ref)
        script.to(rng.uniform(1.1, 1.5), target)
    script.to(1.2, home)
    return script


def _tip_to_tip_script(rng: np.random.Generator) -> _Script:
    home = _placement(rng)
    script = _Script(home)
    open_hand = _with(home, RELAXED)
    script.to(0.8, open_hand)
    for _ in range(7):  # thesis 6.3.1: seven grasps
        script.to(rng.uniform(0.65, 0.8), _with(home, {**RELAXED, **_jitter(TIP_GRIP, rng, 0.02)}))
        script.hold(rng.uniform(0.2, 0.3))
        script.to(rng.uniform(0.65, 0.8), open_hand)
        script.hold(rng.uniform(0.2, 0.3))
    script.to(0.8, home)
    return script


def _finger_flex_script(rng: np.random.Generator) -> _Script:
    home = _placement(rng)
    script = _Script(home)
    script.hold(0.3)
    for finger in FINGERS:
        script.to(rng.uniform(0.8, 1.0), _with(home, _jitter(FINGER_FLEXED[finger], rng, 0.05)))
        script.hold(0.2)
        script.to(rng.uniform(0.8, 1.0), home)
        script.hold(0.3)
    return script


def _object_rotation_script(rng: np.random.Generator) -> _Script:
    home = _placement(rng)
    open_hand = _with(home, {**RELAXED, **OBJECT_APPROACH})
    script = _Script(open_hand)  # starts pre-shaped: a curling index would cross the object
    script.hold(0.3)
    for _ in range(7):  # thesis 6.3.2: seven repetitions
        script.to(rng.uniform(0.5, 0.6), _with(home, {**RELAXED, **OBJECT_GRIP}))
        script.to(rng.uniform(0.9, 1.1), _with(home, {**RELAXED, **_jitter(OBJECT_ROLLED, rng, 0.01)}))
        script.to(rng.uniform(0.45, 0.55), open_hand)
        script.hold(0.25)
    return script


def _fist_script(rng: np.random.Generator) -> _Script:
    home = _placement(rng)
    script = _Script(home)
    script.hold(0.3)
    for _ in range(3):
        script.to(rng.uniform(1.1, 1.3), _with(home, _jitter(FIST, rng, 0.03)))
        script.hold(0.6)
        script.to(rng.uniform(1.1, 1.3), home)
        script.hold(0.4)
    return script


SCRIPTS: dict[Motion, Callable[[np.random.Generator], _Script]] = {
    Motion.WRIST: _wrist_script,
    Motion.TIP_TO_TIP: _tip_to_tip_script,
    Motion.FINGER_FLEX: _finger_flex_script,
    Motion.OBJECT_ROTATION: _object_rotation_script,
    Motion.FIST: _fist_script,
}

ROD_SWEEP_SECONDS = 3.5
ROD_HOLD_SECONDS = 0.5


def nominal_frames(motion: Motion | str, fps: float = 60.0, seed: int = 0) -> int:
    """Frames the motion's script takes at its nominal speed (views: one full set)."""
    motion = Motion.parse(motion)
    if motion is Motion.ROD:
        seconds = 2 * (ROD_SWEEP_SECONDS + ROD_HOLD_SECONDS)
    elif motion is Motion.CHECKERBOARD:
        return 30
    elif motion is Motion.COLOR_PLATES:
        return len(GLOVE_COLORS) * PLATE_ORIENTATIONS
    else:
        seconds = SCRIPTS[motion](np.random.default_rng(seed)).duration
    return int(np.ceil(seconds * fps)) + 1


def _script_times(n_frames: int, fps: float, duration: float) -> np.ndarray:
    """Script time of each frame: real time, slowed so the script fills the frames."""
    t = np.arange(n_frames) / fps
    span = (n_frames - 1) / fps
    return t * (duration / span) if span > duration else t


# the motion generator ------------------------------------------------------------------


def motion_frames(
    motion: Motion | str,
    n_frames: int,
    *,
    fps: float = 60.0,
    seed: int = 0,
    dims: HandDimensions | None = None,
    rig: Rig | None = None,
) -> list[FrameContent]:
    """The ``n_frames`` frame sets of ``motion`` (module docstring).

    Args:
        motion: a :class:`Motion` or its name (``"tip-to-tip"`` ...).
        n_frames: how many frame sets, at least 1.
        fps: frame rate of the recording (60 in the thesis).
        seed: variations of the script (amplitudes, timing, placement, board poses).
        dims: the hand, for objects placed relative to it (default the thesis's).
        rig: the cameras views are designed for (default :func:`thesis_rig`).

    Raises:
        SynthError: an unknown motion, ``n_frames < 1``, ``fps <= 0``, or no valid
            checkerboard pose could be found for the rig.
    """
    motion = Motion.parse(motion)
    if n_frames < 1:
        raise SynthError(f"a motion needs at least one frame, not {n_frames}")
    if not fps > 0.0:
        raise SynthError(f"fps must be positive, is {fps}")
    rng = np.random.default_rng(seed)
    dims = dims if dims is not None else HandDimensions.thesis()
    rig = rig if rig is not None else thesis_rig()
    times = np.arange(n_frames) / fps
    if motion is Motion.ROD:
        return _rod_frames(times, fps, rng)
    if motion is Motion.CHECKERBOARD:
        return _checkerboard_frames(times, rng, rig)
    if motion is Motion.COLOR_PLATES:
        return _color_plate_frames(times, rng, rig)
    script = SCRIPTS[motion](rng)
    poses = [script.at(float(t)) for t in _script_times(n_frames, fps, script.duration)]
    objects: tuple[SceneObject, ...] = ()
    if motion is Motion.OBJECT_ROTATION:
        objects = (_held_object(script, dims),)
    return [
        FrameContent(index=k, time=float(t), pose=p, objects=objects)
        for k, (t, p) in enumerate(zip(times, poses, strict=True))
    ]


def _held_object(script: _Script, dims: HandDimensions) -> Sphere:
    """The black object of ``object-rotation``: a ball between the gripping tips that
    neither tip (of radius from table 4.8) ever enters during the script."""
    first_grip = hand_skeleton(script.segments[1][1], dims)
    centre = (first_grip.centres[(Finger.THUMB, "tip")] + first_grip.centres[(Finger.INDEX, "tip")]) / 2.0
    clearance = np.inf
    for t in np.linspace(0.0, script.duration, 400):
        skeleton = hand_skeleton(script.at(float(t)), dims)
        for finger in (Finger.THUMB, Finger.INDEX):
            gap = (
                np.linalg.norm(skeleton.centres[(finger, "tip")] - centre)
                - dims.joint_diameter(finger, "tip") / 2
            )
            clearance = min(clearance, float(gap))
    return Sphere(centre, max(clearance - 0.5, 5.0), GLOVE_ALBEDO.copy())


def _rod_frames(times: np.ndarray, fps: float, rng: np.random.Generator) -> list[FrameContent]:
    sweep, hold = ROD_SWEEP_SECONDS, ROD_HOLD_SECONDS
    duration = 2 * (sweep + hold)
    near, far = ROD_DEPTHS
    phase = rng.uniform(0, 2 * np.pi, size=4)
    frames = []
    for k, t in enumerate(_script_times(len(times), fps, duration)):
        depth: float
        if t < sweep:
            depth = near + (far - near) * float(minimum_jerk(t / sweep))
        elif t < sweep + hold:
            depth = far
        else:
            depth = far - (far - near) * float(minimum_jerk((t - sweep - hold) / sweep))
        w = 2 * np.pi * t / duration
        centre = np.array([15.0 * np.sin(w + phase[0]), 10.0 * np.sin(2 * w + phase[1]), float(depth)])
        R = rotation_z(np.radians(15.0) * np.sin(w + phase[2])) @ rotation_y(
            np.radians(20.0) * np.sin(w + phase[3])
        )
        axis = R[:, 0]
        ends = np.stack([centre - ROD_LENGTH / 2 * axis, centre + ROD_LENGTH / 2 * axis])
        inset = ROD_SPHERE_RADIUS - 1.0
        yellow = WRIST_COLOR.albedo
        objects: tuple[SceneObject, ...] = (
            Sphere(ends[0], ROD_SPHERE_RADIUS, yellow.copy(), None, WRIST_COLOR.name),
            Sphere(ends[1], ROD_SPHERE_RADIUS, yellow.copy(), None, WRIST_COLOR.name),
            Capsule(ends[0] + inset * axis, ends[1] - inset * axis, ROD_RADIUS, GLOVE_ALBEDO.copy()),
            Capsule(
                centre + np.array([0, ROD_RADIUS, 0]),
                centre + R @ np.array([0, 150.0, 0]),
                6.0,
                GLOVE_ALBEDO.copy(),
            ),
        )
        frames.append(FrameContent(k, float(times[k]), objects=objects, rod=RodTruth(ends)))
    return frames


def _look_rotation(direction: np.ndarray) -> np.ndarray:
    """(3, 3) columns X, Y, Z with Z along ``direction`` and X level (normal to ref Y)."""
    z = direction / np.linalg.norm(direction)
    x = np.cross(np.array([0.0, 1.0, 0.0]), z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _inside_image(rig: Rig, cameras: tuple[int, ...], points: np.ndarray, margin: float) -> bool:
    for number in cameras:
        camera = rig.camera(number)
        width, height = camera.image_size
        if np.any(camera.to_camera(points)[:, 2] < 100.0):
            return False
        uv = camera.project(points)
        if (
            np.any(uv < margin)
            or np.any(uv[:, 0] > width - 1 - margin)
            or np.any(uv[:, 1] > height - 1 - margin)
        ):
            return False
    return True


def _checkerboard_frames(times: np.ndarray, rng: np.random.Generator, rig: Rig) -> list[FrameContent]:
    pair_cycle: tuple[tuple[int, ...], ...] = ((1,), (2,), (1, 2))
    target = rig.convergence_point()
    frames = []
    for k, t in enumerate(times):
        pairs = pair_cycle[k % len(pair_cycle)]
        cameras = tuple(sorted({c for p in pairs for c in (p, p + 1)}))
        eye = np.mean([rig.camera(c).optical_centre for c in cameras], axis=0)
        view = None
        for _ in range(2000):
            depth = rng.uniform(450.0, 800.0)
            centre = eye + _look_rotation(target - eye) @ np.array(
                [rng.uniform(-60, 60), rng.uniform(-50, 50), depth]
            )
            R = (
                _look_rotation(centre - eye)
                @ rotation_x(np.radians(rng.uniform(-30, 30)))
                @ rotation_y(np.radians(rng.uniform(-30, 30)))
                @ rotation_z(np.radians(rng.uniform(-15, 15)))
            )
            cols, rows = BOARD_PATTERN
            middle = np.array([(cols - 1) * BOARD_SQUARE / 2, (rows - 1) * BOARD_SQUARE / 2, 0.0])
            board2ref = np.eye(4)
            board2ref[:3, :3] = R
            board2ref[:3, 3] = centre - R @ middle
            candidate = CheckerboardView(board2ref, pairs)
            outline = candidate.outline_board() @ R.T + board2ref[:3, 3]
            facing = all(
                np.dot(R[:, 2], _unit(centre - rig.camera(c).optical_centre)) > np.cos(np.radians(60.0))
                for c in cameras
            )
            if facing and _inside_image(rig, cameras, outline, BOARD_MIN_PIXEL_MARGIN):
                view = candidate
                break
        if view is None:
            raise SynthError(f"no checkerboard pose fits the views of cameras {cameras}")
        frames.append(FrameContent(k, float(t), objects=tuple(view.quads()), checkerboard=view))
    return frames


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


PLATE_TILTS_DEG = ((0.0, 0.0), (20.0, 0.0), (-20.0, 0.0), (0.0, 25.0), (0.0, -25.0))
"""(about the plate's vertical axis, about its horizontal axis) per orientation."""


def _color_plate_frames(times: np.ndarray, rng: np.random.Generator, rig: Rig) -> list[FrameContent]:
    centre = rig.convergence_point()
    facing = _look_rotation(centre - rig.camera(2).optical_centre)
    names = list(GLOVE_COLORS)
    frames = []
    for k, t in enumerate(times):
        name = names[(k // PLATE_ORIENTATIONS) % len(names)]
        orientation = k % PLATE_ORIENTATIONS
        yaw, pitch = PLATE_TILTS_DEG[orientation]
        roll = rng.uniform(-10.0, 10.0)
        R = (
            facing
            @ rotation_y(np.radians(yaw))
            @ rotation_x(np.radians(pitch))
            @ rotation_z(np.radians(roll))
        )
        plate2ref = np.eye(4)
        plate2ref[:3, :3] = R
        plate2ref[:3, 3] = centre - R @ np.array([PLATE_SIZE / 2, PLATE_SIZE / 2, 0.0])
        view = ColorPlateView(name, orientation, plate2ref)
        frames.append(FrameContent(k, float(t), objects=(view.quad(),), color_plate=view))
    return frames
