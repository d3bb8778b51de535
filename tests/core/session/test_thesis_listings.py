"""The thesis's own listings 1-3 (appendix A.1, A.2) parse as given."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.errors import SessionFormatError
from handle_app.core.hand.anatomy import Finger
from handle_app.core.session.color_thresholds import read_color_thresholds
from handle_app.core.session.hand_dimensions import read_hand_dimensions
from handle_app.core.session.output import read_hand_configuration

LISTINGS = Path(__file__).parents[2] / "data" / "thesis"


def test_listing_1_color_thresholds() -> None:
    thresholds = read_color_thresholds(LISTINGS / "listing_1_color_thresholds.xml", for_session=False)
    blue = thresholds.by_name("blue")
    assert blue.finger is None
    assert [(r.lower.as_tuple(), r.upper.as_tuple()) for r in blue.ranges] == [
        ((107.0, 200.0, 50.0), (118.0, 256.0, 256.0))
    ]
    red = thresholds.by_name("red")
    assert [(r.lower.hue, r.upper.hue) for r in red.ranges] == [(173.0, 180.0), (0.0, 8.0)]
    assert red.ranges[1].lower.saturation == 118.0


def test_listing_1_is_not_enough_for_a_session() -> None:
    with pytest.raises(SessionFormatError, match=r"color_thresholds\.xml: colour 'blue' has no finger"):
        read_color_thresholds(LISTINGS / "listing_1_color_thresholds.xml")


def test_listing_2_hand_dimensions() -> None:
    dims = read_hand_dimensions(LISTINGS / "listing_2_hand_dimensions.xml", partial=True)
    assert dims.fingers[Finger.INDEX].bones == {
        "metacarpal": 95.0,
        "proximal": 49.0,
        "middle": 27.0,
        "distal": 22.0,
    }
    assert dims.wrist_offset == 30.0
    assert dims.wrist_diameter == 46.0
    assert dims.fingers[Finger.THUMB].joints == {"cmc": 25.0, "mcp": 23.5, "ip": 16.0}
    assert dims.joint_diameter(Finger.INDEX, "tip") == 9.0
    assert "finger 'middle'" in dims.missing()
    assert "<markers>" in dims.missing()


def test_listing_2_is_not_enough_for_a_session() -> None:
    with pytest.raises(SessionFormatError, match=r"hand_dimensions\.xml: thumb bone 'carpal'"):
        read_hand_dimensions(LISTINGS / "listing_2_hand_dimensions.xml")


def test_listing_3_hand_configuration() -> None:
    config = read_hand_configuration(LISTINGS / "listing_3_hand_configuration.xml")
    assert config.model_complete
    assert config.frame is None
    assert config.scale_factor == 0.1
    assert config.base_frame is not None
    np.testing.assert_allclose(config.base_frame.origin, [7.56534, 219.871, -119.562])
    # the base frame's axes as printed are orthonormal to the printed precision
    rotation = config.base_frame.base2ref[:3, :3]
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-4)
    assert [f.number for f in config.wrist_chain] == [1]
    assert math.degrees(config.wrist_chain[0].alpha) == pytest.approx(90.0)
    index = config.chains[Finger.INDEX]
    assert [f.number for f in index] == [2, 3, 4, 5, 6]
    assert index[0].a == pytest.approx(93.05589)  # mm: wrist to MCP, table 4.7 says 95
    assert math.degrees(index[0].theta) == pytest.approx(48.432644)
    assert [round(math.degrees(f.alpha)) for f in index] == [-90, 90, 0, 0, 0]  # table 4.11
    assert Finger.THUMB not in config.chains
