"""The command line: one clear line per error, non-zero exit codes, --debug tracebacks."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from handle_app.cli.main import main
from handle_app.core.pipeline.results_index import INDEX_FILE


def test_check_valid_session(make_session, capsys: pytest.CaptureFixture[str]) -> None:
    session = make_session(frames=2)
    assert main(["check", str(session.path)]) == 0
    out = capsys.readouterr().out
    assert "2 frame sets" in out and "session is valid" in out


def test_check_broken_root_is_one_line(make_session, capsys: pytest.CaptureFixture[str]) -> None:
    session = make_session()
    (session.path / "root.xml").write_text("<session>")
    assert main(["check", str(session.path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("handle-app: error: root.xml: not well-formed XML")
    assert "Traceback" not in err


def test_process_names_missing_stereo_file(make_session, capsys: pytest.CaptureFixture[str]) -> None:
    session = make_session()
    (session.path / "p2_stereo.xml").unlink()
    assert main(["process", str(session.path)]) == 2
    err = capsys.readouterr().err
    assert "p2_stereo.xml: file is missing (named by calibration.xml)" in err


def test_check_reports_missing_image(make_session, capsys: pytest.CaptureFixture[str]) -> None:
    session = make_session(frames=2)
    (session.path / "cam_1" / "000000.jpg").unlink()
    assert main(["check", str(session.path)]) == 1
    assert "cam_1/000000.jpg: image of frame 0 is missing" in capsys.readouterr().err


def test_debug_shows_traceback(make_session, capsys: pytest.CaptureFixture[str]) -> None:
    session = make_session()
    (session.path / "root.xml").write_text("<session>")
    assert main(["--debug", "check", str(session.path)]) == 2
    assert "Traceback" in capsys.readouterr().err


def test_every_subcommand_is_registered() -> None:
    from handle_app.cli.main import build_parser

    subparsers = build_parser()._subparsers
    assert subparsers is not None
    choices = subparsers._group_actions[0].choices
    assert isinstance(choices, dict)
    commands = {"check", "process", "export", "measure-fixture", "batch", "synth", "calibrate-pair",
                "calibrate-rig", "calibrate-thresholds", "evaluate-rod", "gui", "record"}  # fmt: skip
    assert set(choices) == commands
    for name, subparser in choices.items():
        assert callable(subparser.get_default("run")), name


def test_console_script_runs(tmp_path: Path) -> None:
    script = Path(sys.executable).parent / "handle-app"
    result = subprocess.run(
        [str(script), "check", str(tmp_path / "nowhere")], capture_output=True, text=True, check=False
    )
    assert result.returncode == 2
    assert result.stderr.strip() == f"handle-app: error: {tmp_path / 'nowhere'}: no such session folder"


@pytest.mark.parametrize(("flag", "scheme"), [([], "all-cameras"), (["--thesis-pairs"], "thesis-pairs")])
def test_process_passes_the_pair_scheme(
    make_session, monkeypatch: pytest.MonkeyPatch, flag: list[str], scheme: str
) -> None:
    from handle_app.core.pipeline import runner

    seen = []
    real = runner.process_session

    def spy(session, options, **kwargs):
        seen.append(options.stereo.scheme)
        return real(session, options, **kwargs)

    monkeypatch.setattr(runner, "process_session", spy)
    session = make_session(frames=1)
    assert main(["process", str(session.path), "--workers", "1", *flag]) in (0, 1)
    assert [str(s) for s in seen] == [scheme]


def test_check_reads_stale_results_without_writing_the_index(
    processed_copy, capsys: pytest.CaptureFixture[str]
) -> None:
    index = processed_copy.output_folder / INDEX_FILE
    index.unlink()
    processed_copy.output_path(4).write_text("<hand_configuration>")
    listing = sorted(p.name for p in processed_copy.path.rglob("*"))
    assert main(["check", str(processed_copy.path)]) == 1
    captured = capsys.readouterr()
    assert "results: 60 frame sets" in captured.out and "unreadable: 1" in captured.out
    assert "output/000004.xml" in captured.err
    assert not index.exists()  # a check is read-only
    assert sorted(p.name for p in processed_copy.path.rglob("*")) == listing
