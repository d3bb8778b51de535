"""``handle-app measure-fixture``: written only when the checks pass; exit codes."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.cli.main import main
from handle_app.core.session import HandConfiguration, LabelledPoint, Session
from handle_app.core.session.hand_dimensions import read_hand_dimensions

TRIANGLE = {
    "w1": np.array([0.0, 21.0, 0.0]),
    "w2": np.array([0.0, -16.0, 0.0]),
    "w3": np.array([0.0, 0.0, 29.0]),
}


def _write_outputs(session: Session, rng: np.random.Generator, *, hidden_every: int = 0) -> None:
    """Processed output/ files whose wrist markers are the triangle, still but for noise."""
    R, _ = cv2.Rodrigues(np.array([0.3, -1.1, 0.4]))
    t = np.array([10.0, 40.0, 620.0])
    for index in session.frame_set_indices():
        markers = []
        if not (hidden_every and index % hidden_every):
            markers = [
                LabelledPoint("wrist", name, R @ v + t + rng.normal(0.0, 0.2, 3))
                for name, v in TRIANGLE.items()
            ]
        session.write_output(HandConfiguration(model_complete=False, frame=index, markers=markers))


def test_a_good_recording_is_measured_and_written(make_session, capsys: pytest.CaptureFixture[str]) -> None:
    session = make_session(frames=20)
    _write_outputs(session, np.random.default_rng(1))
    assert main(["measure-fixture", str(session.path)]) == 0
    out = capsys.readouterr().out
    assert "20 of 20 frame sets (output)" in out and "written to hand_dimensions.xml" in out
    fixture = read_hand_dimensions(session.path / "hand_dimensions.xml").fixture
    assert fixture is not None
    for name, truth in TRIANGLE.items():
        np.testing.assert_allclose(fixture.markers[name], truth, atol=0.2)


def test_dry_run_writes_nothing(make_session, capsys: pytest.CaptureFixture[str]) -> None:
    session = make_session(frames=20)
    _write_outputs(session, np.random.default_rng(2))
    before = (session.path / "hand_dimensions.xml").read_bytes()
    assert main(["measure-fixture", "--dry-run", str(session.path)]) == 0
    assert "nothing written" in capsys.readouterr().out
    assert (session.path / "hand_dimensions.xml").read_bytes() == before


def test_a_failed_check_writes_nothing_and_says_why(make_session, capsys: pytest.CaptureFixture[str]) -> None:
    session = make_session(frames=20)
    _write_outputs(session, np.random.default_rng(3), hidden_every=4)
    before = (session.path / "hand_dimensions.xml").read_bytes()
    assert main(["measure-fixture", str(session.path)]) == 1
    err = capsys.readouterr().err
    assert "not written" in err and "5 of 20" in err and "record" in err
    assert (session.path / "hand_dimensions.xml").read_bytes() == before


def test_unprocessed_images_without_markers_run_the_stages_and_fail(
    make_session, capsys: pytest.CaptureFixture[str]
) -> None:
    session = make_session(frames=3)  # black images
    assert main(["measure-fixture", str(session.path)]) == 1
    captured = capsys.readouterr()
    assert "0 of 3 frame sets (processed)" in captured.out and "not written" in captured.err


def test_no_session_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["measure-fixture", str(tmp_path / "nothing")]) == 2
    assert "no such session folder" in capsys.readouterr().err
