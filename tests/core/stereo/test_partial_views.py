"""Views of markers a camera sees only in part: fragments, and markers behind a nearer one."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind
from handle_app.core.stereo.partial_views import EDGE_LOSS_PX, shows_enough
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.rig import StereoRig
from helpers.stereo_scenes import ScenePoint, film, synth_stereo_rig

RADII_MM = (3.0, 7.5)  # finger, wrist sphere radii
COLOR = "blue"


@pytest.fixture(scope="module")
def rig() -> StereoRig:
    return synth_stereo_rig()


def _radius_px(
    rig: StereoRig, camera: int, centre: np.ndarray, kind: MarkerKind = MarkerKind.FINGER
) -> float:
    view = rig.view(camera)
    radius = RADII_MM[1] if kind is MarkerKind.WRIST else RADII_MM[0]
    return float(view.K[0, 0] * radius / (view.ref2cam[2, :3] @ centre + view.ref2cam[2, 3]))


def _disc_part(centre_px: np.ndarray, radius_px: float, share: float) -> tuple[np.ndarray, float]:
    """Centroid (2,) and area of the part of a disc beyond a horizontal chord that leaves
    ``share`` of it (the rest hidden below an occluder's straight edge), rasterised."""
    step = 0.02
    xs, ys = np.meshgrid(np.arange(-radius_px, radius_px, step), np.arange(-radius_px, radius_px, step))
    grid = np.column_stack([xs.ravel(), ys.ravel()]) + step / 2
    disc = grid[np.hypot(*grid.T) < radius_px]
    edge = np.quantile(disc[:, 1], 1.0 - share)  # the top `share` of the disc's pixels
    part = disc[disc[:, 1] >= edge]
    return centre_px + part.mean(axis=0), len(part) * step**2


def _set_blob(  # noqa: PLR0917 (a blob's fields)
    detections: dict[int, CameraDetections],
    camera: int,
    index: int,
    centroid: np.ndarray,
    area: float,
    kind: MarkerKind = MarkerKind.FINGER,
) -> None:
    detections[camera].blobs[COLOR][index] = Blob(np.asarray(centroid), float(area), 1.0, COLOR, kind)


def _whole_discs(
    rig: StereoRig,
    detections: dict[int, CameraDetections],
    truth: dict[tuple[int, str, int], int],
    centres: list[np.ndarray],
    kind: MarkerKind = MarkerKind.FINGER,
) -> None:
    """Every blob one sphere's whole image at its depth, its rim lost (``EDGE_LOSS_PX``)."""
    for (camera, _, index), n in truth.items():
        radius = _radius_px(rig, camera, centres[n], kind) - EDGE_LOSS_PX
        centroid = detections[camera].blobs[COLOR][index].centroid
        _set_blob(detections, camera, index, centroid, np.pi * radius**2, kind)


def test_a_disc_cut_below_a_third_does_not_show_enough() -> None:
    for radius in (2.0, 3.0, 6.0, 12.0):
        assert shows_enough(radius - EDGE_LOSS_PX, radius, 1.0 / 3.0)  # whole, its rim lost
    assert not shows_enough(np.sqrt(0.15) * 6.0, 6.0, 1.0 / 3.0)
    assert shows_enough(np.sqrt(0.5) * 6.0, 6.0, 1.0 / 3.0)


def test_whole_markers_keep_all_their_views(rig: StereoRig) -> None:
    """Whole discs a pixel of rim short, at 420-850 mm: every marker keeps its three views."""
    centres = [np.array([x, y, z]) for x, y, z in ((-40, 10, 420), (0, -30, 600), (50, 40, 850))]
    detections, truth = film([ScenePoint(c, COLOR) for c in centres])
    _whole_discs(rig, detections, truth, centres)
    points = reconstruct(detections, rig, marker_radii_mm=RADII_MM).points
    assert sorted(sorted(p.blobs) for p in points) == [[1, 2, 3]] * 3


def test_a_fragment_is_not_a_view_of_its_marker(rig: StereoRig) -> None:
    """A 15 mm marker (8.5 px radius) of which camera 3 sees 15 % (its centroid 0.75 radii
    off): the point is the two whole views' alone; with camera 2 seeing a fifth too, no
    two cameras see the marker whole and it has no point (main d3253f8: placed from all
    three). Below a few pixels' radius a fragment and a whole disc short of its rim look
    alike, and the view is kept."""
    centre, wrist = np.array([10.0, -20.0, 480.0]), MarkerKind.WRIST
    detections, truth = film([ScenePoint(centre, COLOR, wrist)])
    _whole_discs(rig, detections, truth, [centre], wrist)

    def part(camera: int, share: float) -> tuple[np.ndarray, float]:
        return _disc_part(
            rig.view(camera).pixels(centre[None])[0], _radius_px(rig, camera, centre, wrist), share
        )

    _set_blob(detections, 3, 0, *part(3, 0.15), wrist)
    (point,) = reconstruct(detections, rig, marker_radii_mm=RADII_MM).points
    assert sorted(point.blobs) == [1, 2]
    assert np.linalg.norm(point.position - centre) < 0.05
    _set_blob(detections, 2, 0, *part(2, 0.2), wrist)
    assert reconstruct(detections, rig, marker_radii_mm=RADII_MM).points == []


def test_a_marker_behind_a_nearer_one_of_its_colour_gives_it_the_blob(rig: StereoRig) -> None:
    """A finger's tip and DIP on one line of sight of camera 2 (the DIP 40 mm nearer):
    camera 2 sees the DIP's disc alone, camera 1 both apart, camera 3 a fragment of the
    tip and not the DIP. The tip, which only camera 1 sees whole, has no point; the DIP
    is placed from cameras 1 and 2 (as sxga-430-pinch-isosceles frame set 3 of the
    independent rig: main d3253f8 labelled the tip, 1.8 mm off, and lost the DIP)."""
    tip = np.array([-20.0, -100.0, 500.0])  # camera 2 is the reference frame
    dip = tip * (1.0 - 40.0 / np.linalg.norm(tip))
    detections, truth = film([ScenePoint(tip, COLOR, cameras=(1, 3)), ScenePoint(dip, COLOR, cameras=(1, 2))])
    _whole_discs(rig, detections, truth, [tip, dip])
    in_3 = next(index for (camera, _, index), n in truth.items() if camera == 3 and n == 0)
    _set_blob(
        detections, 3, in_3, *_disc_part(rig.view(3).pixels(tip[None])[0], _radius_px(rig, 3, tip), 0.2)
    )
    gap = np.hypot(*np.subtract(*rig.view(1).pixels(np.array([tip, dip]))))
    assert gap > _radius_px(rig, 1, tip) + _radius_px(rig, 1, dip)  # camera 1 sees them apart
    points = reconstruct(detections, rig, marker_radii_mm=RADII_MM).points
    assert len(points) == 1, [(p.position.round(1), p.blobs) for p in points]
    assert sorted(points[0].blobs) == [1, 2]
    assert np.linalg.norm(points[0].position - dip) < 0.05
