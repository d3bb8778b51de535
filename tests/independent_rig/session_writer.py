"""Writes independent-rig sessions straight from ``/work/shared/session-format.md`` with lxml (no
``handle_app.core.session`` writers), plus a ground-truth side file ``independent_truth.json``.

Run: ``.venv/bin/python -m independent_rig.session_writer OUT_DIR [NAME ...]`` with ``tests`` on
``PYTHONPATH`` (``benchmarks/bench_independent_rig.py`` does it for you).
"""

from __future__ import annotations

import json
import sys
import zlib
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
from lxml import etree

from independent_rig import hand as hm
from independent_rig.renderer import ALBEDO, Rays, camera_rays, encode_jpeg, render
from independent_rig.rig import Rig, Sensor, thesis_rig

Array = npt.NDArray[np.float64]

# our glove's colours: finger -> colour name; the thumb's colour also marks the wrist fixture
COLORS = {"thumb": "yellow", "index": "azure", "middle": "magenta", "ring": "green", "little": "red"}
WRIST_COLOR = "yellow"
TRUTH_FILE = "independent_truth.json"


@dataclass(frozen=True)
class Scenario:
    """One session: sensor, hand depth (mm), pose, fixture, hand orientation and length."""

    name: str
    sensor: Sensor
    depth: float
    pose: str
    fixture: str
    tilt_deg: float = 0.0
    turn_deg: float = 0.0
    roll_deg: float = 0.0  # about the hand's Y: the fixture's plane no longer along the image rows
    frame_sets: int = 10
    write_fixture: bool = False
    left: bool = False  # a left hand: the right one's mirror image (hand.left_hand)
    seed: int | None = None  # of the sensor noise; None: from the name (CRC-32: the same in every run)


SCENARIOS = {
    s.name: s
    for s in (
        Scenario("vga-600-flat-scalene", Sensor.VGA, 600.0, "flat", "scalene"),
        Scenario("vga-600-fist-isosceles", Sensor.VGA, 600.0, "fist", "isosceles"),
        Scenario("vga-600-pinch-equilateral", Sensor.VGA, 600.0, "pinch", "near-equilateral"),
        Scenario(
            "vga-600-tilted-scalene", Sensor.VGA, 600.0, "flat", "scalene", tilt_deg=35.0, turn_deg=15.0
        ),
        Scenario("vga-600-inclined-isosceles", Sensor.VGA, 600.0, "pinch", "isosceles", roll_deg=30.0),
        Scenario("vga-430-flat-isosceles", Sensor.VGA, 430.0, "spread", "isosceles"),
        Scenario("vga-880-flat-scalene", Sensor.VGA, 880.0, "flat", "scalene"),
        Scenario("vga-1000-flat-scalene", Sensor.VGA, 1000.0, "flat", "scalene"),  # the far end
        Scenario("vga-600-flat-format-triangle", Sensor.VGA, 600.0, "flat", "format-example"),
        Scenario("vga-600-flat-scalene-measured", Sensor.VGA, 600.0, "flat", "scalene", write_fixture=True),
        Scenario("vga-600-flat-scalene-left", Sensor.VGA, 600.0, "flat", "scalene", left=True),
        Scenario("vga-600-fist-isosceles-left", Sensor.VGA, 600.0, "fist", "isosceles", left=True),
        Scenario("sxga-600-flat-scalene", Sensor.SXGA, 600.0, "flat", "scalene"),
        Scenario("sxga-430-pinch-isosceles", Sensor.SXGA, 430.0, "pinch", "isosceles"),
        Scenario(
            "sxga-880-tilted-equilateral", Sensor.SXGA, 880.0, "flat", "near-equilateral", tilt_deg=-30.0
        ),
    )
}

# -- XML helpers --------------------------------------------------------------------------------


def _sub(parent: etree._Element, tag: str, text: str | None = None, **attrs: str) -> etree._Element:
    el = etree.SubElement(parent, tag, {k: str(v) for k, v in attrs.items()})
    if text is not None:
        el.text = text
    return el


def _write(root: etree._Element, path: Path) -> None:
    path.write_bytes(etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True))


def _num(x: float) -> str:
    return f"{x:.6f}"


def _xyz(parent: etree._Element, tag: str, v: Array, **attrs: str) -> None:
    el = _sub(parent, tag, **attrs)
    for axis, value in zip("xyz", v, strict=True):
        _sub(el, axis, _num(float(value)))


def _matrix(parent: etree._Element, tag: str, m: Array) -> None:
    m = np.atleast_2d(np.asarray(m, dtype=np.float64))
    el = _sub(parent, tag, type_id="opencv-matrix")
    _sub(el, "rows", str(m.shape[0]))
    _sub(el, "cols", str(m.shape[1]))
    _sub(el, "dt", "d")
    _sub(el, "data", " ".join(repr(float(x)) for x in m.ravel()))


def write_stereo(path: Path, rig: Rig, pair: int) -> None:
    """p1_stereo.xml / p2_stereo.xml as OpenCV FileStorage XML."""
    left, right = rig.cameras[pair - 1], rig.cameras[pair]
    R, T = (
        (rig.pair1_rotation, rig.pair1_translation)
        if pair == 1
        else (rig.pair2_rotation, rig.pair2_translation)
    )
    root = etree.Element("opencv_storage")
    _sub(root, "image_width", str(left.width))
    _sub(root, "image_height", str(left.height))
    _matrix(root, "K_left", left.K)
    _matrix(root, "D_left", left.D.reshape(1, 5))
    _matrix(root, "K_right", right.K)
    _matrix(root, "D_right", right.D.reshape(1, 5))
    _matrix(root, "R", R)
    _matrix(root, "T", T.reshape(3, 1))
    _sub(root, "rms", "0.1")
    _write(root, path)


def write_root(path: Path, name: str, rig: Rig, description: str) -> None:
    root = etree.Element("session", format="handle-session", version="1")
    _sub(root, "name", name)
    _sub(root, "created", "2026-12-17T04:00:00.000000+00:00")
    _sub(root, "description", description)
    cams = _sub(root, "cameras", count="3")
    for cam, pos in zip(rig.cameras, ("left", "middle", "right"), strict=True):
        c = _sub(
            cams,
            "camera",
            id=str(cam.number),
            position=pos,
            folder=f"cam_{cam.number}",
            data=f"cam_{cam.number}/data.xml",
        )
        _sub(c, "device", f"independent-rig-{cam.number}")
        _sub(c, "width", str(cam.width))
        _sub(c, "height", str(cam.height))
        _sub(c, "pixel_format", "MJPG")
        _sub(c, "fps", "30")
    _sub(root, "calibration", file="calibration.xml")
    _write(root, path)


def write_calibration(path: Path) -> None:
    root = etree.Element("calibration")
    _sub(root, "hand_dimensions", file="hand_dimensions.xml")
    _sub(root, "color_thresholds", file="color_thresholds.xml")
    _sub(root, "reference_camera", "2")
    _sub(root, "stereo_pair", id="1", left_camera="1", right_camera="2", file="p1_stereo.xml")
    _sub(root, "stereo_pair", id="2", left_camera="2", right_camera="3", file="p2_stereo.xml")
    mt = _sub(root, "merge_thresholds")
    for axis, v in zip("xyz", (6.0, 3.0, 7.0), strict=True):
        _sub(mt, axis, _num(v))
    _write(root, path)


def write_hand_dimensions(path: Path, fixture: hm.Fixture | None) -> None:
    root = etree.Element("hand_dimensions")
    bones = _sub(root, "bone_dimensions")
    for finger in hm.FINGERS:
        f = _sub(bones, finger)
        for bname, length in zip(hm.BONE_NAMES[finger], hm.BONES[finger], strict=True):
            _sub(_sub(f, "bone", name=bname), "length", _num(length))
    joints = _sub(root, "joint_dimensions")
    wrist = _sub(joints, "wrist")
    _sub(wrist, "offset", _num(hm.WRIST_OFFSET))
    _sub(_sub(wrist, "joint", name="ru"), "diameter", _num(hm.RU_DIAMETER))
    if fixture is not None:
        fx = _sub(wrist, "fixture")
        for name, v in (
            ("w1", (0, fixture.radial, 0)),
            ("w2", (0, -fixture.ulnar, 0)),
            ("w3", (0, 0, fixture.apex)),
        ):
            _xyz(fx, "marker", np.array(v, dtype=float), name=name)
    for finger in hm.FINGERS:
        f = _sub(joints, finger)
        for jname, d in zip(hm.JOINTS[finger][:3], hm.JOINT_DIAMETERS[finger][:3], strict=True):
            _sub(_sub(f, "joint", name=jname), "diameter", _num(d))
        _sub(_sub(f, "fingertip"), "diameter", _num(hm.JOINT_DIAMETERS[finger][3]))
    markers = _sub(root, "markers")
    _sub(_sub(markers, "finger"), "diameter", _num(hm.FINGER_MARKER_DIAMETER))
    _sub(_sub(markers, "wrist"), "diameter", _num(hm.WRIST_MARKER_DIAMETER))
    _write(root, path)


def write_color_thresholds(path: Path, bounds: dict[str, list[tuple[Array, Array]]]) -> None:
    root = etree.Element("color_thresholds")
    for finger in hm.FINGERS:
        name = COLORS[finger]
        attrs = {"name": name, "finger": finger} | ({"wrist": "1"} if name == WRIST_COLOR else {})
        c = _sub(root, "color", **attrs)
        pairs = bounds[name]
        th = _sub(c, "thresholds", count=str(2 * len(pairs)))
        for k, (lo, hi) in enumerate(pairs):
            for j, (kind, v) in enumerate((("lower", lo), ("upper", hi))):
                t = _sub(th, f"threshold_{2 * k + j + 1}", type=kind)
                for tag, x in zip(("hue", "saturation", "value"), v, strict=True):
                    _sub(t, tag, f"{float(x):.1f}")
    _write(root, path)


# -- colour calibration: as a lab would, from plates (big spheres) under the session's light ------


_RAYS: dict[tuple[Sensor, int], list[Rays]] = {}


def rig_rays(sensor: Sensor, samples: int) -> list[Rays]:
    """The sample rays of the three cameras (undistorting every sample is slow: kept per process)."""
    if (sensor, samples) not in _RAYS:
        _RAYS[(sensor, samples)] = [camera_rays(cam, samples) for cam in thesis_rig(sensor).cameras]
    return _RAYS[(sensor, samples)]


class ThresholdSamples(Enum):
    """What the colour calibration samples: large colour plates (tight saturation bounds: a small
    marker's JPEG chroma is blurred into the dark glove) or glove-size markers at 600 mm."""

    PLATES = "plates"
    MARKERS = "markers"


def calibrate_thresholds(
    rig: Rig, rays: Rays, samples: ThresholdSamples = ThresholdSamples.MARKERS
) -> dict[str, list[tuple[Array, Array]]]:
    """HSV bounds per colour from the pixels of shaded spheres in camera 2 (JPEG decoded), over the
    dark glove; ``rays`` are camera 2's."""
    cam = rig.cameras[1]
    rng = np.random.default_rng(7)
    out: dict[str, list[tuple[Array, Array]]] = {}
    if samples is ThresholdSamples.PLATES:
        spheres = [(np.array([0.0, 0.0, 600.0]), 50.0)]
        core, lo_pct = 0.85, 1.0
    else:
        spheres = [
            (np.array([x, y, 600.0]), r)
            for x in (-60.0, -20.0, 20.0, 60.0)
            for y, r in ((-40.0, 3.0), (0.0, 3.0), (40.0, 7.5))
        ]
        core, lo_pct = 0.6, 2.0
    glove = hm.Sphere(np.array([0.0, 0.0, 900.0]), 280.0, "glove")
    yy, xx = np.mgrid[0 : cam.height, 0 : cam.width]
    for name in ALBEDO:
        markers = [hm.Sphere(c, r, "marker", ("plate", name), name) for c, r in spheres]
        rendered = render(cam, rays, [*markers, glove], rng)
        bgr = cv2.imdecode(np.frombuffer(encode_jpeg(rendered.image), np.uint8), cv2.IMREAD_COLOR)
        assert bgr is not None
        hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV).reshape(-1, 3).astype(np.float64)
        inside = np.zeros(xx.size, dtype=bool)
        for c, r in spheres:
            uv = cam.project(c[None])[0]
            r_px = cam.K[0, 0] * r / c[2]
            inside |= ((xx - uv[0]) ** 2 + (yy - uv[1]) ** 2).ravel() < (core * r_px) ** 2
        px = hsv[inside]
        hue = (px[:, 0] + 90.0) % 180.0  # centred away from the wrap for the statistics
        h_lo = np.percentile(hue, 100.0 - 99.5) - 4.0 - 90.0
        h_hi = np.percentile(hue, 99.5) + 5.0 - 90.0
        s_lo = max(60.0, np.percentile(px[:, 1], lo_pct) - 40.0)
        v_lo = max(45.0, np.percentile(px[:, 2], lo_pct) - 30.0)
        pairs: list[tuple[Array, Array]] = []
        for lo, hi in ((h_lo, h_hi), (h_lo + 180.0, h_hi + 180.0), (h_lo - 180.0, h_hi - 180.0)):
            a, b = max(0.0, np.floor(lo)), min(180.0, np.ceil(hi))
            if a < b:
                pairs.append((np.array([a, s_lo, v_lo]), np.array([b, 256.0, 256.0])))
        out[name] = pairs
    return out


def rewrite_thresholds(folder: Path, samples: ThresholdSamples) -> None:
    """Calibrate the colours again (the images stay) into an existing session's thresholds."""
    sensor = Sensor(json.loads((folder / TRUTH_FILE).read_text())["scenario"]["sensor"])
    rays = rig_rays(sensor, 2)
    write_color_thresholds(
        folder / "color_thresholds.xml", calibrate_thresholds(thesis_rig(sensor), rays[1], samples)
    )


# -- the session ---------------------------------------------------------------------------------


def _frame_pose(sc: Scenario, i: int) -> tuple[hm.Pose, Array, float, float, float]:
    """The pose of frame set i: from a near-flat start towards the scenario's pose, slight drift."""
    target = hm.POSES[sc.pose]
    rest = hm.POSES["flat"]
    w = min(1.0, 0.4 + 0.6 * i / max(1, sc.frame_sets - 1))
    flexion = {
        f: tuple((1 - w) * a + w * b for a, b in zip(rest.flexion[f], target.flexion[f], strict=True))
        for f in hm.FINGERS
    }
    abd = {f: w * target.abduction.get(f, 0.0) for f in hm.FINGERS}
    pose = hm.Pose(target.name, flexion, abd, w * target.wrist_flexion)  # type: ignore[arg-type]
    shift = np.array([12.0 * np.sin(0.35 * i), 6.0 * np.cos(0.27 * i), 10.0 * np.sin(0.21 * i)])
    return pose, shift, sc.tilt_deg + 3.0 * np.sin(0.3 * i), sc.turn_deg + 2.0 * np.cos(0.4 * i), sc.roll_deg


def write_session(out: Path, sc: Scenario, log: bool = False) -> Path:
    """Render and write one scenario's session into out/NAME; returns the session folder."""
    rig = thesis_rig(sc.sensor)
    folder = out / sc.name
    for cam in rig.cameras:
        (folder / f"cam_{cam.number}").mkdir(parents=True, exist_ok=True)
    fixture = hm.FIXTURES[sc.fixture]
    write_root(folder / "root.xml", sc.name, rig, f"independent rig: {sc}")
    write_calibration(folder / "calibration.xml")
    write_stereo(folder / "p1_stereo.xml", rig, 1)
    write_stereo(folder / "p2_stereo.xml", rig, 2)
    write_hand_dimensions(folder / "hand_dimensions.xml", fixture if sc.write_fixture else None)
    rays = rig_rays(sc.sensor, 2)  # 4 samples per pixel
    write_color_thresholds(folder / "color_thresholds.xml", calibrate_thresholds(rig, rays[1]))
    rng = np.random.default_rng(sc.seed if sc.seed is not None else zlib.crc32(sc.name.encode()))
    t0 = 1765620000.0
    data_roots = [etree.Element("data", camera=str(cam.number)) for cam in rig.cameras]
    truth_frames = []
    for i in range(sc.frame_sets):
        pose, shift, tilt, turn, roll = _frame_pose(sc, i)
        state = hm.hand_state(pose, fixture, COLORS, WRIST_COLOR)
        if sc.left:
            state = hm.left_hand(state)
        R, t = hm.hand2ref(sc.depth, tilt, turn, shift, roll)
        spheres_ref = [
            hm.Sphere(R @ s.centre + t, s.radius, s.kind, s.label, s.color)
            for s in state.markers + state.occluders
        ]
        per_cam = []
        for cam, cam_rays, data in zip(rig.cameras, rays, data_roots, strict=True):
            in_cam = [
                hm.Sphere(cam.to_cam(s.centre[None])[0], s.radius, s.kind, s.label, s.color)
                for s in spheres_ref
            ]
            r = render(cam, cam_rays, in_cam, rng)
            fname = f"{i:06d}.jpg"
            (folder / f"cam_{cam.number}" / fname).write_bytes(encode_jpeg(r.image))
            stamp = t0 + (i + 1) / 30.0 + 0.0007 * cam.number
            _sub(data, "frame", index=str(i), file=fname, timestamp=f"{stamp:.6f}", sequence=str(i))
            per_cam.append(r)
        markers = []
        for k, s in enumerate(state.markers):
            assert s.label is not None
            markers.append(
                {
                    "finger": s.label[0],
                    "joint": s.label[1],
                    "xyz": [round(float(x), 4) for x in spheres_ref[k].centre],
                    "unoccluded": [round(r.unoccluded[k], 4) for r in per_cam],
                    "in_image": [r.in_image[k] for r in per_cam],
                }
            )
        p = np.array([-hm.WRIST_OFFSET, 0.0, hm.RU_DIAMETER / 2.0 + hm.WRIST_MARKER_DIAMETER / 2.0])
        truth_frames.append(
            {
                "index": i,
                "markers": markers,
                "base_frame": {
                    "ru": [float(x) for x in t],
                    "p": [float(x) for x in R @ p + t],
                    "x_axis": [float(x) for x in R[:, 0]],
                    "y_axis": [float(x) for x in R[:, 1]],
                    "z_axis": [float(x) for x in R[:, 2]],
                },
            }
        )
        if log:
            print(f"{sc.name}: frame set {i + 1}/{sc.frame_sets}", file=sys.stderr)
    for cam, data in zip(rig.cameras, data_roots, strict=True):
        _write(data, folder / f"cam_{cam.number}" / "data.xml")
    truth = {
        "scenario": {k: (v.value if isinstance(v, Sensor) else v) for k, v in sc.__dict__.items()},
        "fixture_sides_mm": fixture.sides(),
        "frames": truth_frames,
    }
    (folder / TRUTH_FILE).write_text(json.dumps(truth, indent=1))
    return folder


def main(argv: list[str]) -> int:
    if argv and argv[0] == "--rethreshold":  # --rethreshold plates|markers SESSION ...
        for folder in argv[2:]:
            rewrite_thresholds(Path(folder), ThresholdSamples(argv[1]))
        return 0
    out = Path(argv[0])
    names = argv[1:] or list(SCENARIOS)
    for name in names:
        write_session(out, SCENARIOS[name], log=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
