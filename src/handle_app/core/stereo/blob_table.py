"""One camera's blobs as the stereo stage's batched arithmetic wants them.

The stereo stage looks at every camera's blobs several times per frame set (the
detections check, both pairs' correspondences, the third-view check of the other
pair, the reprojection errors of merged points). :class:`BlobTable` reads each blob
once: all centroids in one array, grouped by colour and marker kind, with each
blob's index in its ``CameraDetections.blobs[color]`` list.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handle_app.core.imaging.blobs import CameraDetections, MarkerKind

GroupKey = tuple[str, MarkerKind]
"""A colour and marker kind: the blobs that can be one marker's images."""


@dataclass(frozen=True, eq=False)
class BlobTable:
    """One camera's blobs grouped by (colour, kind).

    Attributes:
        camera: 1, 2 or 3.
        keys: the groups, in the order their first blobs appear (colour by colour in
            the detections' order, then blob by blob).
        indices: group -> each member's index in ``blobs[color]``, in list order.
        starts: group -> its first row in ``centroids``.
        centroids: (N, 2) distorted pixel centroids of all blobs, group after group
            in ``keys`` order, each group's members in list order.
        by_color: colour -> its blobs' centroids as ``[x, y]`` lists, in list order
            (for looking blobs up by index).
    """

    camera: int
    keys: tuple[GroupKey, ...]
    indices: dict[GroupKey, list[int]]
    starts: dict[GroupKey, int]
    centroids: np.ndarray
    by_color: dict[str, list[list[float]]]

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
        flat: list[list[float]] = centroids.tolist()
        indices: dict[GroupKey, list[int]] = {}
        rows: dict[GroupKey, list[int]] = {}
        by_color: dict[str, list[list[float]]] = {}
        row = 0
        for color, listed in detections.blobs.items():
            by_color[color] = flat[row : row + len(listed)]
            for index, blob in enumerate(listed):
                key = (color, blob.kind)
                if key not in indices:
                    indices[key], rows[key] = [], []
                indices[key].append(index)
                rows[key].append(row + index)
            row += len(listed)
        keys = tuple(indices)
        starts: dict[GroupKey, int] = {}
        order: list[int] = []
        for key in keys:
            starts[key] = len(order)
            order.extend(rows[key])
        grouped = centroids if order == list(range(len(order))) else centroids[order]
        return cls(detections.camera, keys, indices, starts, grouped.reshape(-1, 2), by_color)

    def size(self, key: GroupKey) -> int:
        """How many blobs group ``key`` has (0 for a group the camera did not see)."""
        return len(self.indices.get(key, ()))

    def group_centroids(self, key: GroupKey) -> np.ndarray:
        """(n, 2) centroids of group ``key`` (a view; (0, 2) if absent)."""
        start = self.starts.get(key)
        if start is None:
            return np.zeros((0, 2))
        return self.centroids[start : start + len(self.indices[key])]


__all__ = ["BlobTable", "GroupKey"]
