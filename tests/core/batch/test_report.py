"""A batch's row of a session tells what its run did with a killed run's leftovers."""

from __future__ import annotations

from pathlib import Path

from handle_app.core.batch.plan import PlannedSession, PlanStep
from handle_app.core.batch.report import SessionRow, SessionStatus
from handle_app.core.errors import SessionExistsError
from handle_app.core.pipeline.runner import ProcessingSummary

REMOVED = ".output-partial-x: left by a processing run that was killed; this run removed it"


def test_a_run_s_row_names_the_leftovers_it_removed_before_its_problems() -> None:
    summary = ProcessingSummary(frame_sets=2, leftovers=[REMOVED], problems=["frame set 1: no wrist fixture"])
    summary.problem_count = 1
    row = SessionRow.of_run(PlannedSession(Path("/lab/a"), PlanStep.PROCESS, frame_sets=2), summary)
    assert row.message == f"{REMOVED}; frame set 1: no wrist fixture"


def test_a_stopped_run_s_row_keeps_the_notes_of_its_error() -> None:
    error = SessionExistsError("a/output/ already holds 2 results; pass --overwrite to replace them")
    error.add_note(REMOVED)
    row = SessionRow.of_error(PlannedSession(Path("/lab/a"), PlanStep.PROCESS, frame_sets=2), error)
    assert row.status is SessionStatus.FAILED and row.message.endswith(f"replace them; {REMOVED}")
