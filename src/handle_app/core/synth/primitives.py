"""Analytic ray intersection and shading of the scene primitives, one kind per batch.

A batch holds every primitive of one kind (spheres, capsules, boxes, quads) of a scene,
transformed into one camera's frame, as float32 parameter arrays. Rays start at the
camera's optical centre and run along ``(x, y, 1)`` (``x, y`` float32 arrays of
normalised coordinates), so the ray parameter of a hit is its depth Z in mm.

Each method takes ``owner``, an int array broadcastable against ``x`` that says which
primitive of the batch each ray is tested against, so that thousands of rays against
dozens of primitives are one vectorised call. Formulas avoid cancellation in float32
(distances of a centre from a ray, not the quadratic's discriminant).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from handle_app.core.errors import SynthError
from handle_app.core.synth.scene import QuadTexture, Scene

NEAR_MM = 1.0
"""Surfaces nearer than this to a camera are not rendered."""

INF = np.float32(np.inf)

_CUBE = np.array(
    [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64
)  # (8, 3)


def _f32(values: object) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(values, dtype=np.float64), dtype=np.float32)


def _albedo(albedo: object) -> np.ndarray:
    colour = np.asarray(albedo, dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(colour)) or np.any(colour < 0):
        raise SynthError(f"albedo {colour.tolist()} must be finite and non-negative")
    return colour


def _points(ref2cam: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(m, 3) reference-frame points to the camera frame, float64."""
    return np.asarray(points, dtype=np.float64).reshape(-1, 3) @ ref2cam[:3, :3].T + ref2cam[:3, 3]


def sphere_depth(
    x: np.ndarray, y: np.ndarray, centre: tuple[np.ndarray, np.ndarray, np.ndarray], r: np.ndarray
) -> np.ndarray:
    """Depth of the first hit of rays ``(x, y, 1)`` with spheres, inf where missed.

    All arrays are float32 and broadcastable to one shape: the rays ``x, y``, each
    ray's sphere ``centre = (cx, cy, cz)`` and radius ``r``; returns that shape.
    """
    cx, cy, cz = centre
    dd = x * x + y * y + np.float32(1.0)
    tc = (x * cx + y * cy + cz) / dd  # depth of the point of the ray nearest the centre
    ex = cx - tc * x
    ey = cy - tc * y
    ez = cz - tc
    h2 = r * r - (ex * ex + ey * ey + ez * ez)
    hit = (h2 >= 0.0) & (r > 0.0)  # a sphere shrunk below nothing is hit by nothing
    t = tc - np.sqrt(np.where(hit, h2, np.float32(0.0)) / dd)
    return np.where(hit & (t > NEAR_MM), t, INF)


class PrimitiveBatch(ABC):
    """Every primitive of one kind, in one camera's frame.

    Attributes:
        first_ident: index of the batch's first primitive over the whole scene.
    """

    first_ident: int
    solid_pixels = True
    """Whether a pixel wholly covered by one of these may be shaded by one ray."""

    @abstractmethod
    def __len__(self) -> int: ...

    def patches(self, x: np.ndarray, y: np.ndarray, t: np.ndarray, owner: np.ndarray) -> np.ndarray:
        """Which smooth, convex patch of the surface each hit ``t`` (...) is on; -1 for a miss.

        Rays through one convex patch form a convex cone, so a pixel whose four diagonal
        neighbours' centre rays hit the same patch is wholly inside it. Patches: the
        whole primitive for spheres and capsules, a face for boxes, a square of a
        checkerboard.
        """
        return np.where(np.isfinite(t), 0, -1)

    @abstractmethod
    def hulls(self) -> np.ndarray:
        """(m, M, 3) camera-frame points whose convex hull contains each primitive."""

    def far(self) -> np.ndarray:
        """(m,) float32 greatest depth of each primitive's hull."""
        return self.hulls()[..., 2].max(axis=1).astype(np.float32)

    @abstractmethod
    def intersect(
        self, x: np.ndarray, y: np.ndarray, owner: np.ndarray, grow: np.ndarray | float
    ) -> np.ndarray:
        """Depth of the first hit of rays ``(x, y, 1)`` with primitive ``owner``.

        Args:
            x, y: (...) float32 normalised ray coordinates.
            owner: int, broadcastable to ``x``: the primitive each ray is tested against.
            grow: mm by which to grow the primitive (coarse pass), broadcastable to ``x``.

        Returns:
            (...) float32 depths, inf where missed.
        """

    @abstractmethod
    def surface(
        self, x: np.ndarray, y: np.ndarray, t: np.ndarray, owner: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Lambert factor ``max(0, n . light)`` (K,) and albedo (K, 3) at hits ``t`` (K,)."""


class SphereBatch(PrimitiveBatch):
    """Spheres: centres (m, 3) and radii (m,). Markers: always fully sub-sampled."""

    solid_pixels = False

    def __init__(
        self, centres: np.ndarray, radii: np.ndarray, albedos: np.ndarray, light: np.ndarray
    ) -> None:
        self.first_ident = 0
        self.centres = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
        self.radii = np.asarray(radii, dtype=np.float64).reshape(-1)
        self._c = [_f32(self.centres[:, i]) for i in range(3)]
        self._r = _f32(self.radii)
        self._albedo = _f32(albedos).reshape(-1, 3)
        self._light = [np.float32(v) for v in light]

    def __len__(self) -> int:
        return len(self.radii)

    def hulls(self) -> np.ndarray:
        return self.centres[:, None, :] + self.radii[:, None, None] * _CUBE

    def intersect(
        self, x: np.ndarray, y: np.ndarray, owner: np.ndarray, grow: np.ndarray | float
    ) -> np.ndarray:
        cx, cy, cz = (c[owner] for c in self._c)
        return sphere_depth(x, y, (cx, cy, cz), self._r[owner] + np.float32(grow))

    def surface(
        self, x: np.ndarray, y: np.ndarray, t: np.ndarray, owner: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        cx, cy, cz = (c[owner] for c in self._c)
        lx, ly, lz = self._light
        lam = ((t * x - cx) * lx + (t * y - cy) * ly + (t - cz) * lz) / self._r[owner]
        return np.maximum(lam, 0.0), self._albedo[owner]


class CapsuleBatch(PrimitiveBatch):
    """Capsules: segment ends (m, 3) each and radii (m,)."""

    def __init__(
        self, p0: np.ndarray, p1: np.ndarray, radii: np.ndarray, albedos: np.ndarray, light: np.ndarray
    ) -> None:
        self.first_ident = 0
        self.p0 = np.asarray(p0, dtype=np.float64).reshape(-1, 3)
        self.p1 = np.asarray(p1, dtype=np.float64).reshape(-1, 3)
        self.radii = np.asarray(radii, dtype=np.float64).reshape(-1)
        axis = self.p1 - self.p0
        length = np.linalg.norm(axis, axis=1)
        unit = np.where(length[:, None] > 1e-9, axis / np.maximum(length, 1e-300)[:, None], (0.0, 0.0, 1.0))
        w = -self.p0  # the ray origin relative to p0
        wa = np.einsum("ij,ij->i", w, unit)
        q = w - wa[:, None] * unit  # the origin's offset normal to the axis
        self._p0 = [_f32(self.p0[:, i]) for i in range(3)]
        self._p1 = [_f32(self.p1[:, i]) for i in range(3)]
        self._a = [_f32(unit[:, i]) for i in range(3)]
        self._q = [_f32(q[:, i]) for i in range(3)]
        self._wa = _f32(wa)
        self._len = _f32(np.where(length > 1e-9, length, 0.0))
        self._r = _f32(self.radii)
        self._albedo = _f32(albedos).reshape(-1, 3)
        self._light = [np.float32(v) for v in light]

    def __len__(self) -> int:
        return len(self.radii)

    def hulls(self) -> np.ndarray:
        corners = self.radii[:, None, None] * _CUBE
        return np.concatenate([self.p0[:, None, :] + corners, self.p1[:, None, :] + corners], axis=1)

    def intersect(
        self, x: np.ndarray, y: np.ndarray, owner: np.ndarray, grow: np.ndarray | float
    ) -> np.ndarray:
        # The capsule lies inside the infinite cylinder of its axis and radius, so a ray
        # that misses the cylinder misses the capsule; where the ray enters the cylinder
        # between the ends that is the capsule's entry, and where it enters beyond an end
        # the capsule's entry (if any) is on that end's hemisphere.
        r = self._r[owner] + np.float32(grow)
        ax, ay, az = (a[owner] for a in self._a)
        qx, qy, qz = (q[owner] for q in self._q)
        da = x * ax + y * ay + az
        dx = x - da * ax  # the ray direction normal to the axis
        dy = y - da * ay
        dz = np.float32(1.0) - da * az
        dperp2 = np.maximum(dx * dx + dy * dy + dz * dz, np.float32(1e-20))
        ts = -(qx * dx + qy * dy + qz * dz) / dperp2  # closest approach to the axis line
        ex, ey, ez = qx + ts * dx, qy + ts * dy, qz + ts * dz
        h2 = r * r - (ex * ex + ey * ey + ez * ez)
        hit = (h2 >= 0.0) & (r > 0.0)
        tc = ts - np.sqrt(np.where(hit, h2, np.float32(0.0)) / dperp2)
        s = self._wa[owner] + tc * da  # axial coordinate of the cylinder entry
        length = self._len[owner]
        before = s < 0.0
        cap = [np.where(before, c0[owner], c1[owner]) for c0, c1 in zip(self._p0, self._p1, strict=True)]
        t_cap = sphere_depth(x, y, (cap[0], cap[1], cap[2]), r)
        t_side = np.where((tc > NEAR_MM) & (s <= length), tc, t_cap)
        return np.where(hit, np.where(before, t_cap, t_side), INF)

    def surface(
        self, x: np.ndarray, y: np.ndarray, t: np.ndarray, owner: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        p0x, p0y, p0z = (c[owner] for c in self._p0)
        ax, ay, az = (a[owner] for a in self._a)
        px, py, pz = t * x - p0x, t * y - p0y, t - p0z  # hit relative to p0
        s = np.clip(px * ax + py * ay + pz * az, 0.0, self._len[owner])
        lx, ly, lz = self._light
        lam = ((px - s * ax) * lx + (py - s * ay) * ly + (pz - s * az) * lz) / self._r[owner]
        return np.maximum(lam, 0.0), self._albedo[owner]


class _FrameBatch(PrimitiveBatch):
    """Primitives with their own frame ``obj2cam`` (m, 4, 4): rays into that frame."""

    def __init__(self, obj2cam: np.ndarray) -> None:
        self.first_ident = 0
        self.obj2cam = np.asarray(obj2cam, dtype=np.float64).reshape(-1, 4, 4)
        R = self.obj2cam[:, :3, :3]
        origin = -np.einsum("mji,mj->mi", R, self.obj2cam[:, :3, 3])  # camera centre in the object frame
        self._o = [_f32(origin[:, i]) for i in range(3)]
        self._R = [[_f32(R[:, row, col]) for col in range(3)] for row in range(3)]

    def __len__(self) -> int:
        return len(self.obj2cam)

    def _local(
        self, x: np.ndarray, y: np.ndarray, owner: np.ndarray
    ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Ray origins and directions in the object frame, per axis."""
        origin = [o[owner] for o in self._o]
        direction = [
            x * self._R[0][i][owner] + y * self._R[1][i][owner] + self._R[2][i][owner] for i in range(3)
        ]
        return origin, direction


class BoxBatch(_FrameBatch):
    """Oriented boxes: ``box2cam`` (m, 4, 4), half extents (m, 3)."""

    def __init__(self, box2cam: np.ndarray, half: np.ndarray, albedos: np.ndarray, light: np.ndarray) -> None:
        super().__init__(box2cam)
        self.half = np.asarray(half, dtype=np.float64).reshape(-1, 3)
        self._h = _f32(self.half)
        self._albedo = _f32(albedos).reshape(-1, 3)
        self._light_box = _f32(np.einsum("mji,j->mi", self.obj2cam[:, :3, :3], light))  # (m, 3)

    def hulls(self) -> np.ndarray:
        local = self.half[:, None, :] * _CUBE  # (m, 8, 3)
        return np.einsum("mij,mkj->mki", self.obj2cam[:, :3, :3], local) + self.obj2cam[:, None, :3, 3]

    def intersect(
        self, x: np.ndarray, y: np.ndarray, owner: np.ndarray, grow: np.ndarray | float
    ) -> np.ndarray:
        origin, direction = self._local(x, y, owner)
        near = np.full(np.broadcast_shapes(x.shape, np.shape(owner)), -INF, dtype=np.float32)
        far = np.full_like(near, INF)
        empty = np.zeros(near.shape, dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for i in range(3):
                h = self._h[owner, i] + np.float32(grow)
                empty |= h <= 0.0  # shrunk below nothing
                d = direction[i]
                inv = np.float32(1.0) / np.where(np.abs(d) < 1e-12, np.float32(1e-12), d)
                t1 = (-h - origin[i]) * inv
                t2 = (h - origin[i]) * inv
                near = np.maximum(near, np.minimum(t1, t2))
                far = np.minimum(far, np.maximum(t1, t2))
        return np.where((near <= far) & (near > NEAR_MM) & ~empty, near, INF)

    def _faces(
        self, x: np.ndarray, y: np.ndarray, t: np.ndarray, owner: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Axis (...) of the face each hit is on (largest relative coordinate) and its (...) sign."""
        origin, direction = self._local(x, y, owner)
        t = np.where(np.isfinite(t), t, np.float32(0.0))
        local = np.stack([o + t * d for o, d in zip(origin, direction, strict=True)], axis=-1)  # (..., 3)
        face = np.argmax(np.abs(local) / self._h[owner], axis=-1)
        sign = np.sign(np.take_along_axis(local, face[..., None], axis=-1)[..., 0])
        return face, sign

    def patches(self, x: np.ndarray, y: np.ndarray, t: np.ndarray, owner: np.ndarray) -> np.ndarray:
        face, sign = self._faces(x, y, t, owner)
        return np.where(np.isfinite(t), 2 * face + (sign > 0), -1)

    def surface(
        self, x: np.ndarray, y: np.ndarray, t: np.ndarray, owner: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        face, sign = self._faces(x, y, t, owner)
        lam = sign * np.take_along_axis(self._light_box[owner], face[:, None], axis=-1)[:, 0]
        return np.maximum(lam, 0.0), self._albedo[owner]


class QuadBatch(_FrameBatch):
    """Flat rectangles in their XY plane, ``quad2cam`` (m, 4, 4), sizes (m, 2); lit on both sides."""

    def __init__(
        self,
        quad2cam: np.ndarray,
        sizes: np.ndarray,
        albedos: np.ndarray,
        light: np.ndarray,
        *,
        albedos_alt: np.ndarray,
        squares: np.ndarray,
    ) -> None:
        super().__init__(quad2cam)
        self.sizes = np.asarray(sizes, dtype=np.float64).reshape(-1, 2)
        self._size = _f32(self.sizes)
        self._albedo = _f32(albedos).reshape(-1, 3)
        self._albedo_alt = _f32(albedos_alt).reshape(-1, 3)
        self._square = _f32(squares).reshape(-1)  # 0: uniform
        self._lam = _f32(np.abs(self.obj2cam[:, :3, 2] @ light))  # |n . light| per quad

    def hulls(self) -> np.ndarray:
        w, h = self.sizes[:, 0], self.sizes[:, 1]
        zero = np.zeros_like(w)
        local = np.stack([np.stack([zero, zero, zero], -1), np.stack([w, zero, zero], -1),
                          np.stack([zero, h, zero], -1), np.stack([w, h, zero], -1)], axis=1)  # fmt: skip
        return np.einsum("mij,mkj->mki", self.obj2cam[:, :3, :3], local) + self.obj2cam[:, None, :3, 3]

    def _plane_hit(self, x: np.ndarray, y: np.ndarray, owner: np.ndarray) -> tuple[np.ndarray, ...]:
        origin, direction = self._local(x, y, owner)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -origin[2] / direction[2]
        return t, origin[0] + t * direction[0], origin[1] + t * direction[1]

    def intersect(
        self, x: np.ndarray, y: np.ndarray, owner: np.ndarray, grow: np.ndarray | float
    ) -> np.ndarray:
        t, qx, qy = self._plane_hit(x, y, owner)
        g = np.float32(grow)
        inside = (qx >= -g) & (qx <= self._size[owner, 0] + g) & (qy >= -g) & (qy <= self._size[owner, 1] + g)
        return np.where(inside & (t > NEAR_MM), t, INF)

    def patches(self, x: np.ndarray, y: np.ndarray, t: np.ndarray, owner: np.ndarray) -> np.ndarray:
        _, qx, qy = self._plane_hit(x, y, owner)
        square = self._square[owner]
        safe = np.where(square > 0, square, np.float32(np.inf))  # uniform: one patch
        with np.errstate(invalid="ignore"):
            i = np.nan_to_num(np.floor(qx / safe), nan=0.0, posinf=0.0, neginf=0.0).astype(np.int64)
            j = np.nan_to_num(np.floor(qy / safe), nan=0.0, posinf=0.0, neginf=0.0).astype(np.int64)
        return np.where(np.isfinite(t), (i + (1 << 20)) * (1 << 21) + (j + (1 << 20)), -1)

    def surface(
        self, x: np.ndarray, y: np.ndarray, t: np.ndarray, owner: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        _, qx, qy = self._plane_hit(x, y, owner)
        square = self._square[owner]
        checker = square > 0
        safe = np.where(checker, square, np.float32(1.0))
        odd = checker & ((np.floor(qx / safe) + np.floor(qy / safe)) % 2 == 1)
        albedo = np.where(odd[:, None], self._albedo_alt[owner], self._albedo[owner])
        return self._lam[owner], albedo


def prepare_batches(scene: Scene, ref2cam: np.ndarray, light: np.ndarray) -> list[PrimitiveBatch]:
    """The scene's spheres, capsules, boxes and quads in one camera's frame, in that order.

    Args:
        scene: primitives in the reference frame.
        ref2cam: (4, 4) the camera's pose.
        light: (3,) unit vector towards the light in the camera frame.

    Returns:
        Four batches; primitive ``k`` of the scene (spheres first, in scene order, then
        capsules, boxes, quads) is ``first_ident + j`` of its batch.
    """
    ref2cam = np.asarray(ref2cam, dtype=np.float64)
    for sphere in scene.spheres:
        if not sphere.radius > 0:
            raise SynthError(f"a sphere's radius must be positive, is {sphere.radius}")
    for capsule in scene.capsules:
        if not capsule.radius > 0:
            raise SynthError(f"a capsule's radius must be positive, is {capsule.radius}")
    for box in scene.boxes:
        if not np.all(np.asarray(box.half_extents, dtype=np.float64) > 0):
            raise SynthError(
                f"a box's half extents must be positive, are {np.asarray(box.half_extents).tolist()}"
            )
    for quad in scene.quads:
        if not (quad.size[0] > 0 and quad.size[1] > 0):
            raise SynthError(f"a quad's size must be positive, is {quad.size}")
        if quad.texture is QuadTexture.CHECKERBOARD and not quad.square > 0:
            raise SynthError("a checkerboard quad needs a positive square size")

    def stack(values: list[np.ndarray], width: int) -> np.ndarray:
        return np.array(values, dtype=np.float64).reshape(-1, width)

    spheres = SphereBatch(
        _points(ref2cam, stack([s.centre for s in scene.spheres], 3)),
        np.array([s.radius for s in scene.spheres], dtype=np.float64),
        stack([_albedo(s.albedo) for s in scene.spheres], 3),
        light,
    )
    capsules = CapsuleBatch(
        _points(ref2cam, stack([c.p0 for c in scene.capsules], 3)),
        _points(ref2cam, stack([c.p1 for c in scene.capsules], 3)),
        np.array([c.radius for c in scene.capsules], dtype=np.float64),
        stack([_albedo(c.albedo) for c in scene.capsules], 3),
        light,
    )
    boxes = BoxBatch(
        np.array([ref2cam @ np.asarray(b.box2ref, dtype=np.float64) for b in scene.boxes]).reshape(-1, 4, 4),
        stack([b.half_extents for b in scene.boxes], 3),
        stack([_albedo(b.albedo) for b in scene.boxes], 3),
        light,
    )
    quads = QuadBatch(
        np.array([ref2cam @ np.asarray(q.quad2ref, dtype=np.float64) for q in scene.quads]).reshape(-1, 4, 4),
        stack([np.asarray(q.size, dtype=np.float64) for q in scene.quads], 2),
        stack([_albedo(q.albedo) for q in scene.quads], 3),
        light,
        albedos_alt=stack([_albedo(q.albedo_alt) for q in scene.quads], 3),
        squares=np.array(
            [q.square if q.texture is QuadTexture.CHECKERBOARD else 0.0 for q in scene.quads],
            dtype=np.float64,
        ),
    )
    batches: list[PrimitiveBatch] = [spheres, capsules, boxes, quads]
    first = 0
    for batch in batches:
        batch.first_ident = first
        first += len(batch)
    return batches
