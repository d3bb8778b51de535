"""The session model: every file of the session format, typed dataclasses in and out.

See ``../shared/session-format.md`` (the contract) and :class:`Session`.
"""

from handle_app.core.session.calibration_index import CalibrationIndex, StereoPairReference
from handle_app.core.session.calibration_set import CalibrationSet
from handle_app.core.session.color_thresholds import ColorThresholds, HsvBound, HsvRange, MarkerColor
from handle_app.core.session.frames import CameraFrames, FrameRecord, frame_file_name
from handle_app.core.session.hand_dimensions import FingerDimensions, HandDimensions, MarkerDimensions
from handle_app.core.session.image_census import ImageCensus
from handle_app.core.session.output import (
    BaseFrame,
    DHFrame,
    HandConfiguration,
    LabelledPoint,
    Problem,
)
from handle_app.core.session.root import CameraDescription, CameraPosition, SessionDescription
from handle_app.core.session.session import FrameSet, Session, SessionIssue, Severity
from handle_app.core.session.stereo import StereoCalibration
from handle_app.core.session.xmlio import XmlExtras

__all__ = [
    "BaseFrame",
    "CalibrationIndex",
    "CalibrationSet",
    "CameraDescription",
    "CameraFrames",
    "CameraPosition",
    "ColorThresholds",
    "DHFrame",
    "FingerDimensions",
    "FrameRecord",
    "FrameSet",
    "HandConfiguration",
    "HandDimensions",
    "HsvBound",
    "HsvRange",
    "ImageCensus",
    "LabelledPoint",
    "MarkerColor",
    "MarkerDimensions",
    "Problem",
    "Session",
    "SessionDescription",
    "SessionIssue",
    "Severity",
    "StereoCalibration",
    "StereoPairReference",
    "XmlExtras",
    "frame_file_name",
]
