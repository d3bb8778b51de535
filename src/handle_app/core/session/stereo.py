"""``p1_stereo.xml`` / ``p2_stereo.xml``: one calibrated stereo pair (OpenCV FileStorage).

The file is read with ``cv2.FileStorage`` after a strict well-formedness check with
lxml, and written with ``cv2.FileStorage`` (then atomically moved into place). Nodes
this version does not know are kept and written back.

Convention (Bouguet / OpenCV): ``X_right = R @ X_left + T``, lengths in mm.
"""

from __future__ import annotations

import functools
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from lxml import etree

from handle_app.core.errors import SessionFormatError
from handle_app.core.session.xmlio import (
    MAX_XML_BYTES,
    Node,
    XmlExtras,
    parse_float,
    parse_xml_bytes,
    read_regular_file,
    write_bytes_atomic,
)

MATRIX_NODES: dict[str, tuple[tuple[int, int], ...]] = {
    "K_left": ((3, 3),),
    "K_right": ((3, 3),),
    "D_left": ((1, 5), (5, 1)),
    "D_right": ((1, 5), (5, 1)),
    "R": ((3, 3),),
    "T": ((3, 1), (1, 3)),
}
SCALAR_NODES = ("image_width", "image_height", "rms")
MATRIX_TYPES = ("d", "f")
ROTATION_TOLERANCE = 1e-5


@dataclass(eq=False)
class StereoCalibration:
    """One stereo pair's intrinsics, distortion and left-to-right transform.

    Attributes:
        image_size: (width, height) in pixels the calibration belongs to.
        K_left, K_right: (3, 3) camera matrices.
        D_left, D_right: (5,) distortion ``k1 k2 p1 p2 k3``.
        R: (3, 3) rotation from the left camera frame to the right camera frame.
        T: (3,) translation in mm, ``X_right = R @ X_left + T``.
        rms: stereo reprojection RMS in pixels, where known.
        extras: top-level nodes this version does not know, kept for writing back.
    """

    image_size: tuple[int, int]
    K_left: np.ndarray
    D_left: np.ndarray
    K_right: np.ndarray
    D_right: np.ndarray
    R: np.ndarray
    T: np.ndarray
    rms: float | None = None
    extras: XmlExtras = field(default_factory=XmlExtras)

    def __post_init__(self) -> None:
        self.K_left = np.asarray(self.K_left, dtype=np.float64).reshape(3, 3)
        self.K_right = np.asarray(self.K_right, dtype=np.float64).reshape(3, 3)
        self.D_left = np.asarray(self.D_left, dtype=np.float64).reshape(5)
        self.D_right = np.asarray(self.D_right, dtype=np.float64).reshape(5)
        self.R = np.asarray(self.R, dtype=np.float64).reshape(3, 3)
        self.T = np.asarray(self.T, dtype=np.float64).reshape(3)
        self.image_size = (int(self.image_size[0]), int(self.image_size[1]))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StereoCalibration):
            return NotImplemented
        return (
            self.image_size == other.image_size
            and all(
                np.array_equal(getattr(self, n), getattr(other, n))
                for n in ("K_left", "D_left", "K_right", "D_right", "R", "T")
            )
            and self.rms == other.rms
            and self.extras == other.extras
        )

    @property
    def baseline(self) -> float:
        """Distance between the two optical centres in mm."""
        return float(np.linalg.norm(self.right_centre_in_left()))

    def right_centre_in_left(self) -> np.ndarray:
        """(3,) the right camera's optical centre in the left camera frame: ``-R.T @ T``."""
        return -self.R.T @ self.T

    @property
    def left2right(self) -> np.ndarray:
        """(4, 4) homogeneous transform from the left camera frame to the right."""
        transform = np.eye(4)
        transform[:3, :3] = self.R
        transform[:3, 3] = self.T
        return transform


def read_stereo(path: Path, label: str | None = None, *, named_by: str | None = None) -> StereoCalibration:
    """Read a stereo pair file; every matrix must be present once and of the contract's shape.

    The FileStorage XML is read with the strict reader, not ``cv2.FileStorage``, whose
    parser converts silently: a matrix of type ``u`` is read as bytes, a scalar that is
    not a number as 1.8e308, and of a node that appears twice one is taken.
    """
    path = Path(path)
    label = label or path.name
    data = read_regular_file(path, label, limit=MAX_XML_BYTES, named_by=named_by)
    if not data.lstrip(b"\xef\xbb\xbf").startswith(b"<?xml"):
        raise SessionFormatError(
            label, 'does not start with the XML declaration <?xml version="1.0"?> that OpenCV needs; add it'
        )
    tree = parse_xml_bytes(data, label)
    if tree.tag != "opencv_storage":
        raise SessionFormatError(label, f"root element is <{tree.tag}>, expected <opencv_storage>")
    root = Node(tree, label, "")  # element paths name the node alone: <K_left>
    known = set(MATRIX_NODES) | set(SCALAR_NODES)
    present = [c for c in tree if isinstance(c.tag, str)]
    extras = XmlExtras(children=tuple(etree.tostring(c) for c in present if c.tag not in known))
    matrices = {name: _read_matrix(root.child(name), shapes) for name, shapes in MATRIX_NODES.items()}
    width = _read_size(root.child("image_width"))
    height = _read_size(root.child("image_height"))
    rms_node = root.optional_child("rms")
    rms = None if rms_node is None else rms_node.float_text()
    calibration = StereoCalibration(
        image_size=(width, height),
        K_left=matrices["K_left"],
        D_left=matrices["D_left"],
        K_right=matrices["K_right"],
        D_right=matrices["D_right"],
        R=matrices["R"],
        T=matrices["T"],
        rms=rms,
        extras=extras,
    )
    check_stereo(calibration, label)
    return calibration


def _read_matrix(node: Node, shapes: tuple[tuple[int, int], ...]) -> np.ndarray:
    """An ``opencv-matrix`` node of floating-point type (``dt`` d or f) and one of ``shapes``."""
    if node.optional_attr("type_id") != "opencv-matrix":
        raise node.error('is not an opencv-matrix (type_id="opencv-matrix")')
    rows = node.child("rows").int_text()
    cols = node.child("cols").int_text()
    dt = node.text_child("dt")
    if dt not in MATRIX_TYPES:
        raise node.child("dt").error(
            f"matrix type '{dt}' is not a floating-point type ({' or '.join(MATRIX_TYPES)}); "
            "write the matrix as doubles"
        )
    if (rows, cols) not in shapes:
        want = " or ".join(f"{r}x{c}" for r, c in shapes)
        raise node.error(f"matrix is {rows}x{cols}, expected {want}")
    data = node.child("data")
    words = data.text().split()
    if len(words) != rows * cols:
        raise data.error(f"holds {len(words)} values; a {rows}x{cols} matrix has {rows * cols}")

    def not_a_number(word: str) -> SessionFormatError:
        return data.error(f"'{word}' is not a number (a finite decimal such as 12.5)")

    values = [parse_float(w, functools.partial(not_a_number, w)) for w in words]
    return np.array(values, dtype=np.float64).reshape(rows, cols)


def _read_size(node: Node) -> int:
    value = node.int_text()
    if value <= 0:
        raise node.error(f"must be a positive whole number of pixels, is {value}")
    return value


def check_stereo(calibration: StereoCalibration, label: str) -> None:
    """Check the values a usable pair needs: camera matrices, a rotation, a baseline."""
    for side in ("left", "right"):
        K = getattr(calibration, f"K_{side}")
        if not (K[0, 0] > 0 and K[1, 1] > 0):
            raise SessionFormatError(label, "focal lengths must be positive", element=f"K_{side}")
        if not np.allclose(K[2], (0.0, 0.0, 1.0)) or K[1, 0] != 0.0:
            raise SessionFormatError(
                label, "is not a camera matrix (last row must be 0 0 1)", element=f"K_{side}"
            )
    R = calibration.R
    if not np.allclose(R @ R.T, np.eye(3), atol=ROTATION_TOLERANCE) or np.linalg.det(R) < 0:
        raise SessionFormatError(label, "is not a rotation matrix (R R^T != I or det < 0)", element="R")
    if calibration.baseline <= 0.0:
        raise SessionFormatError(label, "baseline is zero; the two cameras cannot coincide", element="T")
    if calibration.rms is not None and not calibration.rms >= 0.0:
        raise SessionFormatError(label, "must be a non-negative number", element="rms")


def stereo_bytes(calibration: StereoCalibration) -> bytes:
    """The file's content, written by ``cv2.FileStorage`` (plus kept unknown nodes)."""
    with tempfile.TemporaryDirectory(prefix="handle-stereo-") as tmp:
        tmp_path = Path(tmp) / "stereo.xml"
        storage = cv2.FileStorage(str(tmp_path), cv2.FILE_STORAGE_WRITE, "UTF-8")
        try:
            storage.write("image_width", int(calibration.image_size[0]))
            storage.write("image_height", int(calibration.image_size[1]))
            storage.write("K_left", calibration.K_left)
            storage.write("D_left", calibration.D_left.reshape(1, 5))
            storage.write("K_right", calibration.K_right)
            storage.write("D_right", calibration.D_right.reshape(1, 5))
            storage.write("R", calibration.R)
            storage.write("T", calibration.T.reshape(3, 1))
            if calibration.rms is not None:
                storage.write("rms", float(calibration.rms))
        finally:
            storage.release()
        data = tmp_path.read_bytes()
    if calibration.extras:
        root = parse_xml_bytes(data, "stereo.xml")
        calibration.extras.apply(root)
        data = b'<?xml version="1.0" encoding="UTF-8"?>\n' + etree.tostring(root, encoding="UTF-8") + b"\n"
    return data


def write_stereo(path: Path, calibration: StereoCalibration) -> None:
    """Check ``calibration`` and write it atomically to ``path``."""
    check_stereo(calibration, Path(path).name)
    write_bytes_atomic(Path(path), stereo_bytes(calibration))
