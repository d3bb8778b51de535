"""Ray-cast a :class:`~handle_app.core.synth.scene.Scene` through a camera's real lens.

Every covered pixel is sampled by ``S x S`` rays (``supersample``), each the exact
inverse of the camera's distortion at its sub-sample position (cached per camera, see
:meth:`CameraModel.subsample_rays`). Rays are intersected analytically with spheres,
capsules, boxes and quads; a depth buffer keeps the nearest surface per sub-sample;
surfaces are Lambert-shaded by the scene's directional lights plus ambient light
(tinted or white), without shadows; the background is black (thesis 5.1.4), or a
*backdrop* image rendered once (a wall far behind the scene) that shows through
wherever the frame's surfaces leave a pixel or part of one uncovered. A pixel's value is the mean
of its sub-samples, so the edge of a 5 px marker is area-sampled and its centroid is
sub-pixel true.

Only pixels that can see a primitive are sampled: each primitive's convex hull is
projected to a pixel bounding box; a coarse pass with one ray per pixel against the
primitive grown by ``COARSE_PAD_PX`` pixels picks the pixels it may touch; only those
get the ``S x S`` exact rays, except "solid" pixels (:data:`SOLID_PIXELS`) wholly inside
one smooth patch of one primitive that nothing else may touch, which one ray shades.
Spheres (the markers) are always fully sub-sampled. All primitives of one kind are
intersected in one vectorised call (:mod:`handle_app.core.synth.primitives`).

Units: mm, the scene in the reference frame (camera 2), rays in each camera's frame
from its optical centre along ``(x, y, 1)``, so a hit's ray parameter is its depth Z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handle_app.core.errors import SynthError
from handle_app.core.synth.primitives import INF, NEAR_MM, PrimitiveBatch, prepare_batches
from handle_app.core.synth.rig import CameraModel, Rig, subsample_offsets
from handle_app.core.synth.scene import Lighting, MarkerId, Quad, Scene

SUPERSAMPLE = 4
"""Default sub-samples per pixel side (16 rays per covered pixel)."""

VISIBLE_FRACTION = 0.5
"""A marker is ``visible`` in a camera when at least this fraction of the sub-samples
its sphere would cover with nothing in front of it (and an unbounded sensor) show it.
Half a marker still segments to a blob, but its centroid is then biased: accuracy
tests that need an unbiased centroid should ask for ``coverage`` close to 1."""

COARSE_PAD_PX = 1.0
"""How much the coarse pass grows each primitive, in pixels at its far depth.

A pixel's footprint lies within 0.71 px of its centre, and the barrel distortion of
these lenses widens a pixel's angle by at most ~6 % inside the image, so 1 px is
conservative (``test_render`` checks the coarse pass loses no sub-sample)."""

BBOX_MARGIN_PX = 1
"""Pixels added on every side of each projected bounding box."""

SOLID_PIXELS = True
"""Shade a pixel by its centre ray alone where one patch of one primitive (not a
sphere) wholly covers it and no other primitive may touch it. Coverage stays exact;
the shading is the centre's instead of the mean over the pixel, which differs only
where the shading bends inside a pixel (a capsule's terminator: a few % of albedo).
False: every covered pixel gets S x S rays."""
_BORDER_STEPS = 9


@dataclass(frozen=True)
class MarkerVisibility:
    """How one marker sphere appears in one camera.

    Attributes:
        marker: which marker.
        color: its colour name, as in the scene.
        centre_px: (2,) the sphere centre projected through the camera model (pixels).
        depth: Z of the sphere centre in the camera frame (mm).
        unoccluded_samples: sub-samples the sphere covers with nothing in front of it,
            counted also beyond the image border (0 when wholly outside the image).
        visible_samples: sub-samples inside the image where it is the nearest surface.
        coverage: ``visible_samples / unoccluded_samples`` (0 when it covers none).
        visible: ``coverage >= VISIBLE_FRACTION`` (or the threshold asked for).
    """

    marker: MarkerId
    color: str | None
    centre_px: np.ndarray
    depth: float
    unoccluded_samples: int
    visible_samples: int
    coverage: float
    visible: bool


@dataclass(eq=False)
class Rendering:
    """One camera's rendering of a scene.

    Attributes:
        camera: the camera number (1, 2, 3).
        image: (H, W, 3) float32 linear RGB; 0 is black, 1 a white surface fully lit.
        markers: one entry per marker sphere of the scene, in scene order.
        supersample: sub-samples per pixel side used.
    """

    camera: int
    image: np.ndarray
    markers: list[MarkerVisibility]
    supersample: int

    def marker(self, marker: MarkerId) -> MarkerVisibility:
        """The visibility of ``marker`` in this camera."""
        for entry in self.markers:
            if entry.marker == marker:
                return entry
        raise SynthError(f"the scene has no marker {marker.finger} {marker.joint}")


def pixel_boxes(camera: CameraModel, hulls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixel bounding boxes of primitives from their hulls, not clipped to the image.

    Args:
        hulls: (m, M, 3) camera-frame points whose convex hull contains each primitive.

    Returns:
        (m, 4) int ``u0 v0 u1 v1`` (ends exclusive) and (m,) bool, False where the
        primitive is wholly outside the field of view. A primitive crossing the camera
        plane gets the whole image.
    """
    width, height = camera.image_size
    m = len(hulls)
    boxes = np.zeros((m, 4), dtype=np.int64)
    if m == 0:
        return boxes, np.zeros(0, dtype=bool)
    z = hulls[..., 2]
    crossing = np.any(z <= NEAR_MM, axis=1)
    behind = np.all(z <= NEAR_MM, axis=1)
    xy = hulls[..., :2] / np.where(z[..., None] > NEAR_MM, z[..., None], 1.0)
    x_lo, x_hi, y_lo, y_hi = camera.normalized_bounds()
    x0 = np.maximum(xy[..., 0].min(axis=1), x_lo)
    x1 = np.minimum(xy[..., 0].max(axis=1), x_hi)
    y0 = np.maximum(xy[..., 1].min(axis=1), y_lo)
    y1 = np.minimum(xy[..., 1].max(axis=1), y_hi)
    inside = (x0 <= x1) & (y0 <= y1)
    # The distortion maps the border of a normalised rectangle onto the border of its image.
    s = np.linspace(0.0, 1.0, _BORDER_STEPS)
    xs = x0[:, None] + s * (x1 - x0)[:, None]  # (m, steps)
    ys = y0[:, None] + s * (y1 - y0)[:, None]
    ones = np.ones_like(s)
    border_x = np.concatenate([xs, xs, x0[:, None] * ones, x1[:, None] * ones], axis=1)
    border_y = np.concatenate([y0[:, None] * ones, y1[:, None] * ones, ys, ys], axis=1)
    uv = camera.normalized_to_pixels(np.stack([border_x, border_y], axis=-1))  # (m, 4 steps, 2)
    boxes[:, 0] = np.floor(uv[..., 0].min(axis=1) + 0.5) - BBOX_MARGIN_PX
    boxes[:, 1] = np.floor(uv[..., 1].min(axis=1) + 0.5) - BBOX_MARGIN_PX
    boxes[:, 2] = np.floor(uv[..., 0].max(axis=1) + 0.5) + BBOX_MARGIN_PX + 1
    boxes[:, 3] = np.floor(uv[..., 1].max(axis=1) + 0.5) + BBOX_MARGIN_PX + 1
    boxes[crossing] = (0, 0, width, height)
    return boxes, (inside | crossing) & ~behind


def _clip(boxes: np.ndarray, valid: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """(m, 4) boxes clipped to the image and (m,) bool, True where anything is left."""
    clipped = boxes.copy()
    clipped[:, [0, 2]] = np.clip(clipped[:, [0, 2]], 0, width)
    clipped[:, [1, 3]] = np.clip(clipped[:, [1, 3]], 0, height)
    return clipped, valid & (clipped[:, 0] < clipped[:, 2]) & (clipped[:, 1] < clipped[:, 3])


def _box_pixels(boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pixel of every box, row-major per box: (N,) rows, (N,) columns, (N,) box index."""
    widths = boxes[:, 2] - boxes[:, 0]
    sizes = widths * (boxes[:, 3] - boxes[:, 1])
    owner = np.repeat(np.arange(len(boxes)), sizes)
    starts = np.cumsum(sizes) - sizes
    local = np.arange(int(sizes.sum())) - np.repeat(starts, sizes)
    w = widths[owner]
    return boxes[owner, 1] + local // w, boxes[owner, 0] + local % w, owner


def _inside_patch(
    patch: np.ndarray, vs: np.ndarray, us: np.ndarray, box_of: np.ndarray, boxes: np.ndarray
) -> np.ndarray:
    """(N,) True where a pixel's four diagonal neighbours hit the same patch as it does.

    Args:
        patch: (N,) patch id of each pixel's centre ray, -1 for a miss, in
            :func:`_box_pixels` order.
        vs, us, box_of: (N,) the pixels and the box of each, from :func:`_box_pixels`.
        boxes: (m, 4) the boxes.
    """
    widths = boxes[:, 2] - boxes[:, 0]
    heights = boxes[:, 3] - boxes[:, 1]
    starts = np.cumsum(widths * heights) - widths * heights
    lu, lv = us - boxes[box_of, 0], vs - boxes[box_of, 1]
    w, h = widths[box_of], heights[box_of]
    inside = patch >= 0
    for du, dv in ((-1, -1), (1, -1), (-1, 1), (1, 1)):
        nu, nv = lu + du, lv + dv
        valid = (nu >= 0) & (nu < w) & (nv >= 0) & (nv < h)
        neighbour = starts[box_of] + np.where(valid, nv * w + nu, 0)
        inside &= valid & (patch[neighbour] == patch)
    return inside


@dataclass(eq=False)
class _Hits:
    """The exact sub-samples of one batch that hit their primitive.

    Attributes:
        flat: (K,) flat sub-sample indices into the region buffers.
        depth: (K,) float32 hit depths.
        x, y: (K,) float32 the sub-samples' rays.
        owner: (K,) index of the primitive within its batch.
        ident: (K,) int32 the primitive's index over the whole scene.
    """

    flat: np.ndarray
    depth: np.ndarray
    x: np.ndarray
    y: np.ndarray
    owner: np.ndarray
    ident: np.ndarray


def _offscreen_samples(
    camera: CameraModel, batch: PrimitiveBatch, j: int, box: np.ndarray, supersample: int
) -> int:
    """Sub-samples of primitive ``j`` of ``batch`` (unoccluded) in the pixels of ``box``
    that lie outside the image."""
    width, height = camera.image_size
    vv, uu = np.mgrid[box[1] : box[3], box[0] : box[2]]
    outside = (uu < 0) | (uu >= width) | (vv < 0) | (vv >= height)
    if not outside.any():
        return 0
    pixels = np.stack([uu[outside], vv[outside]], axis=-1).astype(np.float64)  # (n, 2)
    uv = pixels[:, None, :] + subsample_offsets(supersample)[None]  # (n, S*S, 2)
    xy = camera.pixels_to_normalized(uv).astype(np.float32)
    owner = np.full((len(pixels), 1), j)
    return int(np.count_nonzero(np.isfinite(batch.intersect(xy[..., 0], xy[..., 1], owner, 0.0))))


@dataclass(frozen=True)
class _Region:
    """The window of the image the buffers cover: pixels ``u0 <= u < u1, v0 <= v < v1``."""

    u0: int
    v0: int
    u1: int
    v1: int

    @property
    def width(self) -> int:
        return self.u1 - self.u0

    @property
    def n_pixels(self) -> int:
        return (self.v1 - self.v0) * self.width

    def pixel(self, vs: np.ndarray, us: np.ndarray) -> np.ndarray:
        """(N,) flat region index of image pixels (N,) rows ``vs``, (N,) columns ``us``."""
        return (vs - self.v0) * self.width + (us - self.u0)


@dataclass(eq=False)
class _Candidates:
    """The pixels of one batch the coarse pass kept: (N,) rows, columns, owners, and
    (N,) True where the pixel lies wholly inside one patch of its primitive."""

    vs: np.ndarray
    us: np.ndarray
    owner: np.ndarray
    interior: np.ndarray


def _coarse_pass(
    batch: PrimitiveBatch,
    boxes: np.ndarray,
    kept: np.ndarray,
    centre_rays: np.ndarray | None,
    grow_per_mm: float,
) -> _Candidates | None:
    """One ray per pixel of each kept (m, 4) box against its primitive grown by the pad.

    A pixel whose four diagonal neighbours' centre rays hit the same convex patch as its
    own is wholly inside that patch. ``centre_rays`` (H, W, 2), None: keep every pixel.
    """
    index = np.nonzero(kept)[0]
    if len(index) == 0:
        return None
    vs, us, box_of = _box_pixels(boxes[index])
    owner = index[box_of]
    interior = np.zeros(len(vs), dtype=bool)
    if centre_rays is not None:
        x, y = centre_rays[vs, us, 0], centre_rays[vs, us, 1]
        if SOLID_PIXELS and batch.solid_pixels:
            patch = batch.patches(x, y, batch.intersect(x, y, owner, 0.0), owner)
            interior = _inside_patch(patch, vs, us, box_of, boxes[index])
        near = np.isfinite(batch.intersect(x, y, owner, grow_per_mm * batch.far()[owner]))
        vs, us, owner, interior = vs[near], us[near], owner[near], interior[near]
    return _Candidates(vs, us, owner, interior)


def _fine_pass(
    batch: PrimitiveBatch,
    vs: np.ndarray,
    us: np.ndarray,
    owner: np.ndarray,
    *,
    pixel: np.ndarray,
    rays: np.ndarray,
) -> _Hits:
    """The S x S exact rays of pixels (N,) ``vs, us`` (region index ``pixel``) against
    primitives ``owner``; ``rays`` is the camera's (H, W, S*S, 2) cache."""
    S2 = rays.shape[2]
    block = rays[vs, us]  # (n, S2, 2)
    t = batch.intersect(block[..., 0], block[..., 1], owner[:, None], 0.0)  # (n, S2)
    hit = np.isfinite(t)
    flat = pixel[:, None] * S2 + np.arange(S2)  # (n, S2)
    sample_owner = np.broadcast_to(owner[:, None], hit.shape)[hit]
    return _Hits(
        flat=flat[hit],
        depth=t[hit],
        x=block[..., 0][hit],
        y=block[..., 1][hit],
        owner=sample_owner,
        ident=(batch.first_ident + sample_owner).astype(np.int32),
    )


@dataclass(frozen=True, eq=False)
class _Shading:
    """How hits are lit: the scene's lighting and, for each further light, the scene's
    batches prepared for that light's direction (parallel to the main batches).

    Attributes:
        lighting: the scene's lighting.
        extra: per further light, the four batches of :func:`prepare_batches`.
        ambient: (3,) float32 linear-RGB ambient intensity.
        rgb: (L,) of (3,) float32 linear-RGB intensities, the main light first.
    """

    lighting: Lighting
    extra: list[list[PrimitiveBatch]]
    ambient: np.ndarray
    rgb: list[np.ndarray]

    def shade(
        self,
        kind: int,
        batch: PrimitiveBatch,
        *,
        x: np.ndarray,
        y: np.ndarray,
        t: np.ndarray,
        owner: np.ndarray,
    ) -> np.ndarray:
        """(K, 3) linear RGB of hits (K,) of ``batch`` (batch number ``kind``): albedo
        times (ambient + sum over the lights of intensity * Lambert)."""
        lambert, albedo = batch.surface(x, y, t, owner)
        lighting = self.lighting
        if lighting.is_plain:
            return albedo * (lighting.ambient + lighting.intensity * lambert)[:, None]
        light = self.ambient[None, :] + lambert[:, None] * self.rgb[0][None, :]
        for k, batches in enumerate(self.extra, start=1):
            lam, _ = batches[kind].surface(x, y, t, owner)
            light = light + lam[:, None] * self.rgb[k][None, :]
        return albedo * light


def _camera_light(direction: np.ndarray, camera: CameraModel) -> np.ndarray:
    """(3,) unit direction towards a light in the camera frame."""
    light = camera.R @ np.asarray(direction, dtype=np.float64).reshape(3)
    norm = float(np.linalg.norm(light))
    if not norm > 0:
        raise SynthError("the light direction must not be zero")
    return light / norm


def _draw(
    batches: list[PrimitiveBatch],
    clipped: list[np.ndarray],
    keep: list[np.ndarray],
    camera: CameraModel,
    *,
    shading: _Shading,
    supersample: int,
) -> tuple[np.ndarray, _Region, np.ndarray, np.ndarray, np.ndarray] | None:
    """Ray-cast every batch into the region their boxes cover.

    Returns:
        None if nothing is in view, else the (h, w, 3) float64 region image, the region,
        per sphere of ``batches[0]`` its (m,) unoccluded and (m,) visible in-image
        sub-sample counts, and the (h, w) fraction of each pixel a surface covers.
    """
    if not any(k.any() for k in keep):
        return None
    present = np.concatenate([c[k] for c, k in zip(clipped, keep, strict=True)])
    region = _Region(
        int(present[:, 0].min()), int(present[:, 1].min()), int(present[:, 2].max()), int(present[:, 3].max())
    )
    S2 = supersample * supersample
    rows = (region.v0, region.v1)
    centre_rays = camera.subsample_rays(1, rows)[:, :, 0, :] if supersample > 1 else None  # (H, W, 2)
    rays = camera.subsample_rays(supersample, rows)  # (H, W, S2, 2), valid in the region's rows
    grow_per_mm = COARSE_PAD_PX / float(min(camera.K[0, 0], camera.K[1, 1]))
    coarse = [
        _coarse_pass(batch, box, kept, centre_rays, grow_per_mm)
        for batch, box, kept in zip(batches, clipped, keep, strict=True)
    ]

    # A pixel wholly inside one patch of one primitive that no other primitive may touch
    # is "solid": one ray at its centre gives its colour. All others get S x S rays.
    cover = np.zeros(region.n_pixels, dtype=np.int64)
    for candidates in coarse:
        if candidates is not None:
            cover += np.bincount(region.pixel(candidates.vs, candidates.us), minlength=region.n_pixels)
    image = np.zeros((region.n_pixels, 3), dtype=np.float64)
    covered = np.zeros(region.n_pixels, dtype=np.float64)  # fraction of each pixel a surface covers
    hits: list[_Hits | None] = []
    for kind, (batch, candidates) in enumerate(zip(batches, coarse, strict=True)):
        if candidates is None:
            hits.append(None)
            continue
        vs, us, owner = candidates.vs, candidates.us, candidates.owner
        pixel = region.pixel(vs, us)
        solid = candidates.interior & (cover[pixel] == 1)  # never for spheres
        if solid.any() and centre_rays is not None:
            x, y = centre_rays[vs[solid], us[solid], 0], centre_rays[vs[solid], us[solid], 1]
            t = batch.intersect(x, y, owner[solid], 0.0)
            if not np.all(np.isfinite(t)):  # cannot happen for a wholly covered pixel
                raise SynthError("internal error: a solid pixel's centre ray missed its primitive")
            image[pixel[solid]] = shading.shade(kind, batch, x=x, y=y, t=t, owner=owner[solid])
            covered[pixel[solid]] = 1.0
            vs, us, owner, pixel = vs[~solid], us[~solid], owner[~solid], pixel[~solid]
        hits.append(_fine_pass(batch, vs, us, owner, pixel=pixel, rays=rays))

    # Depth test over every kind at once, then one winner per sub-sample.
    depth = np.full(region.n_pixels * S2, INF, dtype=np.float32)
    ident = np.full(region.n_pixels * S2, -1, dtype=np.int32)
    found = [h for h in hits if h is not None]
    for found_hits in found:
        np.minimum.at(depth, found_hits.flat, found_hits.depth)
    for found_hits in found:
        nearest = found_hits.depth == depth[found_hits.flat]
        ident[found_hits.flat[nearest]] = found_hits.ident[nearest]

    # Shade each final sub-sample once and average the sub-samples into pixels.
    spheres = batches[0]
    unoccluded = np.zeros(len(spheres), dtype=np.int64)
    visible = np.zeros(len(spheres), dtype=np.int64)
    pixel_of: list[np.ndarray] = []
    shades: list[np.ndarray] = []
    for kind, (batch, h) in enumerate(zip(batches, hits, strict=True)):
        if h is None:
            continue
        win = ident[h.flat] == h.ident
        if batch is spheres:
            unoccluded += np.bincount(h.owner, minlength=len(spheres))
            visible += np.bincount(h.owner[win], minlength=len(spheres))
        if win.any():
            shades.append(
                shading.shade(kind, batch, x=h.x[win], y=h.y[win], t=h.depth[win], owner=h.owner[win])
            )
            pixel_of.append(h.flat[win] // S2)
    if shades:
        pixel = np.concatenate(pixel_of)
        shade = np.concatenate(shades)
        for c in range(3):
            image[:, c] += np.bincount(pixel, weights=shade[:, c], minlength=region.n_pixels) / S2
        covered += np.bincount(pixel, minlength=region.n_pixels) / S2
    shape = (region.v1 - region.v0, region.width)
    return image.reshape(*shape, 3), region, unoccluded, visible, covered.reshape(shape)


def render_camera(
    scene: Scene,
    camera: CameraModel,
    *,
    supersample: int = SUPERSAMPLE,
    visible_fraction: float = VISIBLE_FRACTION,
    backdrop: np.ndarray | None = None,
) -> Rendering:
    """Render ``scene`` as ``camera`` sees it.

    Args:
        scene: primitives in the reference frame (mm).
        camera: the camera, with its lens distortion.
        supersample: S, rays per pixel side inside primitives (1 = one ray per pixel).
        visible_fraction: the coverage from which a marker counts as ``visible``.
        backdrop: (H, W, 3) linear RGB of what lies behind everything in the scene (a
            wall, rendered once by :func:`render_backdrop`); None: black.

    Returns:
        The (H, W, 3) float32 linear RGB image and each marker's visibility.
    """
    if supersample < 1:
        raise SynthError(f"supersample must be at least 1, is {supersample}")
    width, height = camera.image_size
    lighting = scene.lighting
    lights = lighting.lights()
    batches = prepare_batches(scene, camera.ref2cam, _camera_light(lights[0][0], camera))  # spheres first
    shading = _Shading(
        lighting,
        [prepare_batches(scene, camera.ref2cam, _camera_light(d, camera)) for d, _ in lights[1:]],
        lighting.ambient_rgb().astype(np.float32),
        [rgb.astype(np.float32) for _, rgb in lights],
    )

    boxes: list[np.ndarray] = []
    clipped: list[np.ndarray] = []
    keep: list[np.ndarray] = []
    for batch in batches:
        box, valid = pixel_boxes(camera, batch.hulls())
        box_clipped, kept = _clip(box, valid, width, height)
        boxes.append(box)
        clipped.append(box_clipped)
        keep.append(kept)

    if backdrop is None:
        image = np.zeros((height, width, 3), dtype=np.float32)
    else:
        if backdrop.shape != (height, width, 3):
            raise SynthError(
                f"camera {camera.number}: the backdrop is {backdrop.shape}, the image {height}x{width}"
            )
        image = np.array(backdrop, dtype=np.float32)
    unoccluded = np.zeros(len(batches[0]), dtype=np.int64)
    visible = np.zeros(len(batches[0]), dtype=np.int64)
    drawn = _draw(batches, clipped, keep, camera, shading=shading, supersample=supersample)
    if drawn is not None:
        region_image, region, unoccluded, visible, covered = drawn
        window = (slice(region.v0, region.v1), slice(region.u0, region.u1))
        if backdrop is not None:  # what the surfaces leave uncovered shows the backdrop
            region_image += (1.0 - covered)[..., None] * backdrop[window]
        image[window] = region_image

    markers: list[MarkerVisibility] = []
    indices = [k for k, sphere in enumerate(scene.spheres) if sphere.marker is not None]
    centres = np.array([np.asarray(scene.spheres[k].centre, dtype=np.float64).reshape(3) for k in indices])
    centres_px = camera.project(centres.reshape(-1, 3))
    depths = camera.to_camera(centres.reshape(-1, 3))[:, 2]
    for i, k in enumerate(indices):
        sphere = scene.spheres[k]
        assert sphere.marker is not None
        total = int(unoccluded[k])
        if keep[0][k] and np.any(boxes[0][k] != clipped[0][k]):  # cut by the image border
            total += _offscreen_samples(camera, batches[0], k, boxes[0][k], supersample)
        coverage = int(visible[k]) / total if total else 0.0
        markers.append(
            MarkerVisibility(
                marker=sphere.marker,
                color=sphere.color,
                centre_px=centres_px[i],
                depth=float(depths[i]),
                unoccluded_samples=total,
                visible_samples=int(visible[k]),
                coverage=coverage,
                visible=total > 0 and coverage >= visible_fraction,
            )
        )
    return Rendering(camera=camera.number, image=image, markers=markers, supersample=supersample)


def render_rig(
    scene: Scene, rig: Rig, *, supersample: int = SUPERSAMPLE, backdrops: list[np.ndarray] | None = None
) -> list[Rendering]:
    """Render ``scene`` through cameras 1, 2 and 3 of ``rig``, in that order, each in
    front of its backdrop (see :func:`render_camera`) where ``backdrops`` are given."""
    return [
        render_camera(
            scene, camera, supersample=supersample, backdrop=None if backdrops is None else backdrops[k]
        )
        for k, camera in enumerate(rig.cameras)
    ]


def render_backdrop(
    quads: list[Quad], lighting: Lighting, rig: Rig, *, supersample: int = SUPERSAMPLE
) -> list[np.ndarray]:
    """(H, W, 3) linear RGB of ``quads`` alone through cameras 1, 2 and 3: the backdrop
    of every frame set in front of them. A pixel the frame's surfaces partly cover
    mixes them with the backdrop pixel's mean, so a backdrop must be far behind
    everything else and smooth at the scale of a pixel's part."""
    scene = Scene(quads=list(quads), lighting=lighting)
    return [render_camera(scene, camera, supersample=supersample).image for camera in rig.cameras]
