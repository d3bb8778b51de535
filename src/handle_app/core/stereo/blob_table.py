"""One camera's blobs as the stereo stage's batched arithmetic wants them.

The stereo stage looks at every camera's blobs several times per frame set (the
detections check, both pairs' correspondences, the third-view check of the other
pair, the reprojection errors of merged points). :class:`BlobTable` reads each blob
once: all centroids in one array, grouped by colour, with each blob's index in its
``CameraDetections.blobs[color]`` list, its equivalent radius and its kind (a blob of
the wrist colour may be either kind: the stereo stage decides at its depth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from handle_app.core.imaging.blobs import CameraDetections, MarkerKind

GroupKey = str
"""A colour: the blobs that can be one marker's images."""
KIND_CODES = {MarkerKind.FINGER: 0, MarkerKind.WRIST: 1, MarkerKind.UNDECIDED: 2}
"""``BlobTable.kinds`` codes."""
CODE_KINDS = {code: kind for kind, code in KIND_CODES.items()}


@dataclass(frozen=True, eq=False)
class BlobTable:
    """One camera's blobs grouped by colour.

    Attributes:
        camera: 1, 2 or 3.
        keys: the colours that have blobs, in the detections' order.
        indices: group -> each member's index in ``blobs[color]``, in list order.
        starts: group -> its first row in ``centroids``.
        centroids: (N, 2) distorted pixel centroids of all blobs, group after group
            in ``keys`` order, each group's members in list order.
        by_color: colour -> its blobs' centroids as ``[x, y]`` lists, in list order
            (for looking blobs up by index).
        radii: (N,) equivalent radii ``sqrt(area / pi)``, in ``centroids`` order.
        radius_list: ``radii`` as plain floats (for looking single blobs up: a numpy
            scalar read costs a call).
        kinds: (N,) int :data:`KIND_CODES` of the image stage's kinds, in that order.
    """

    camera: int
    keys: tuple[GroupKey, ...]
    indices: dict[GroupKey, list[int]]
    starts: dict[GroupKey, int]
    centroids: np.ndarray
    by_color: dict[str, list[list[float]]]
    radii: np.ndarray
    kinds: np.ndarray
    radius_list: list[float]

    @classmethod
    def from_detections(cls, detections: CameraDetections, centroids: np.ndarray | None = None) -> BlobTable:
        """The table of ``detections``, whose blobs passed
        :func:`handle_app.core.stereo.reconstruct.check_detections`.

        ``centroids`` are the (N, 2) centroids of all blobs colour by colour in list
        order, where the caller has them already (one array for all blobs).
        """
        blobs = [blob for listed in detections.blobs.values() for blob in listed]
        if centroids is None:
            centroids = np.array([blob.centroid for blob in blobs], dtype=np.float64).reshape(-1, 2)
        return cls.from_columns(
            detections, centroids, [blob.area for blob in blobs], [KIND_CODES[blob.kind] for blob in blobs]
        )

    @classmethod
    def from_columns(
        cls, detections: CameraDetections, centroids: np.ndarray, areas: list[float], kinds: list[int]
    ) -> BlobTable:
        """:meth:`from_detections` with every blob's centroid ((N, 2)), area and
        :data:`KIND_CODES` kind read already (colour by colour, in list order)."""
        flat: list[list[float]] = centroids.tolist()
        indices: dict[GroupKey, list[int]] = {}
        starts: dict[GroupKey, int] = {}
        by_color: dict[str, list[list[float]]] = {}
        row = 0
        for color, listed in detections.blobs.items():
            by_color[color] = flat[row : row + len(listed)]
            if listed:
                indices[color] = list(range(len(listed)))
                starts[color] = row
            row += len(listed)
        radii = np.sqrt(np.array(areas, dtype=np.float64) / math.pi)
        return cls(
            detections.camera,
            tuple(indices),
            indices,
            starts,
            centroids.reshape(-1, 2),
            by_color,
            radii,
            np.array(kinds, dtype=np.int64),
            radii.tolist(),
        )

    def without(self, used: set[tuple[str, int]]) -> BlobTable:
        """This table without the blobs ``used`` (colour, index in ``blobs[color]``); the
        others keep their indices, so matches of the smaller table name the same blobs."""
        if not used:
            return self
        indices: dict[GroupKey, list[int]] = {}
        starts: dict[GroupKey, int] = {}
        rows: list[int] = []
        for key in self.keys:
            kept = [
                (row, index)
                for row, index in enumerate(self.indices[key], start=self.starts[key])
                if (key, index) not in used
            ]
            if kept:
                starts[key] = len(rows)
                indices[key] = [index for _, index in kept]
                rows.extend(row for row, _ in kept)
        return BlobTable(
            self.camera,
            tuple(indices),
            indices,
            starts,
            self.centroids[rows].reshape(-1, 2),
            self.by_color,
            self.radii[rows],
            self.kinds[rows],
            [self.radius_list[row] for row in rows],
        )

    def size(self, key: GroupKey) -> int:
        """How many blobs group ``key`` has (0 for a group the camera did not see)."""
        return len(self.indices.get(key, ()))

    def radius(self, key: GroupKey, index: int) -> float:
        """The equivalent radius (px) of blob ``index`` of group ``key`` (its position in
        the group: the index in ``blobs[color]`` where the table is a camera's whole)."""
        return self.radius_list[self.starts[key] + index]


__all__ = ["BlobTable", "GroupKey"]
