"""A batch's report: one row per session (frame sets, outcomes, problems, time)."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from pathlib import Path

from handle_app.core.batch.plan import PlannedSession, PlanStep
from handle_app.core.pipeline.runner import FrameOutcome, ProcessingSummary
from handle_app.core.session.xmlio import write_bytes_atomic


class SessionStatus(StrEnum):
    """How one session of a batch ended."""

    COMPLETE = "complete"  # processed; every frame set complete, no problem
    DEGRADED = "degraded"  # processed; some frame sets degraded or failed, or problems listed
    FAILED = "failed"  # not processed: unreadable, or the run stopped with an error
    UP_TO_DATE = "up-to-date"  # skipped: its results are current
    LEFT = "left"  # skipped: stale results and no --overwrite
    NOT_RUN = "not-run"  # the batch was stopped before its turn


@dataclass
class SessionRow:
    """One line of the report.

    Attributes:
        session: the session folder.
        status: how it ended.
        frame_sets: frame sets processed (or found, where it was skipped).
        complete, degraded, failed: frame sets by outcome.
        problems: problems the run listed.
        seconds: wall time of its run (from its first result to its commit).
        message: the error or the reason it was skipped; the first problems otherwise.
    """

    session: str
    status: SessionStatus
    frame_sets: int = 0
    complete: int = 0
    degraded: int = 0
    failed: int = 0
    problems: int = 0
    seconds: float = 0.0
    message: str = ""

    @classmethod
    def skipped(cls, planned: PlannedSession) -> SessionRow:
        """The row of a session the plan does not process."""
        status = {
            PlanStep.UP_TO_DATE: SessionStatus.UP_TO_DATE,
            PlanStep.EXISTS: SessionStatus.LEFT,
            PlanStep.UNREADABLE: SessionStatus.FAILED,
        }.get(planned.step, SessionStatus.NOT_RUN)
        return cls(str(planned.path), status, frame_sets=planned.frame_sets, message=planned.message)

    @classmethod
    def of_run(cls, planned: PlannedSession, summary: ProcessingSummary) -> SessionRow:
        """The row of a session that was processed."""
        outcomes = summary.outcomes
        degraded = summary.finished_with_problems or outcomes[FrameOutcome.DEGRADED] > 0
        return cls(
            str(planned.path),
            SessionStatus.DEGRADED if degraded else SessionStatus.COMPLETE,
            frame_sets=summary.frame_sets,
            complete=outcomes[FrameOutcome.COMPLETE],
            degraded=outcomes[FrameOutcome.DEGRADED],
            failed=outcomes[FrameOutcome.FAILED],
            problems=summary.problem_count,
            seconds=summary.seconds,
            message="; ".join([*summary.leftovers, *summary.problems[:3]]),  # a killed run's folders first
        )

    @classmethod
    def not_run(cls, planned: PlannedSession, message: str) -> SessionRow:
        """The row of a session the batch was stopped before (or while) processing."""
        return cls(str(planned.path), SessionStatus.NOT_RUN, frame_sets=planned.frame_sets, message=message)

    @classmethod
    def of_error(cls, planned: PlannedSession, error: BaseException) -> SessionRow:
        """The row of a session whose run stopped with ``error`` (its old results are kept)."""
        told = "; ".join([str(error), *getattr(error, "__notes__", ())])  # notes: what the run did first
        return cls(str(planned.path), SessionStatus.FAILED, frame_sets=planned.frame_sets, message=told)


@dataclass
class BatchReport:
    """Every session's row, in the order the batch listed them, and the batch's totals."""

    rows: list[SessionRow] = field(default_factory=list)
    seconds: float = 0.0
    engine: str = ""

    def count(self, status: SessionStatus) -> int:
        """Sessions that ended with ``status``."""
        return sum(1 for row in self.rows if row.status is status)

    @property
    def processed_frame_sets(self) -> int:
        """Frame sets processed by this batch (skipped sessions not counted)."""
        return sum(row.frame_sets for row in self.rows if row.status in _PROCESSED)

    @property
    def finished_with_problems(self) -> bool:
        """A session failed, was degraded, was left or was not run."""
        return any(row.status not in (SessionStatus.COMPLETE, SessionStatus.UP_TO_DATE) for row in self.rows)

    def summary(self) -> str:
        """The closing lines: sessions by status, frame sets and rate."""
        rate = self.processed_frame_sets / self.seconds if self.seconds > 0 else 0.0
        counts = ", ".join(f"{s.value}: {self.count(s)}" for s in SessionStatus if self.count(s))
        return (
            f"sessions: {len(self.rows)} ({counts or 'none'})\n"
            f"frame sets processed: {self.processed_frame_sets} in {self.seconds:.1f} s ({rate:.1f}/s"
            f"{', ' + self.engine if self.engine else ''})"
        )

    def table(self) -> str:
        """The rows as an aligned text table."""
        header = ("session", "status", "frame sets", "complete", "degraded", "failed", "problems", "s")
        lines = [
            (
                row.session,
                row.status.value,
                str(row.frame_sets),
                str(row.complete),
                str(row.degraded),
                str(row.failed),
                str(row.problems),
                f"{row.seconds:.1f}",
            )
            for row in self.rows
        ]
        widths = [max(len(h), *(len(line[i]) for line in lines)) for i, h in enumerate(header)]
        text = [
            "  ".join(
                cell.ljust(w) if i < 2 else cell.rjust(w)
                for i, (cell, w) in enumerate(zip(r, widths, strict=True))
            )
            for r in [header, *lines]
        ]
        notes = [f"  {row.session}: {row.message}" for row in self.rows if row.message]
        return "\n".join(text + (["", "notes:", *notes] if notes else []))

    def to_csv(self) -> str:
        """One header line and one line per session."""
        buffer = io.StringIO()
        names = list(SessionRow.__dataclass_fields__)
        writer = csv.DictWriter(buffer, fieldnames=names, lineterminator="\n")
        writer.writeheader()
        for row in self.rows:
            record = asdict(row)
            record["status"] = row.status.value
            record["seconds"] = f"{row.seconds:.3f}"
            writer.writerow(record)
        return buffer.getvalue()

    def to_json(self) -> str:
        """The rows and totals as JSON."""
        rows = [{**asdict(row), "status": row.status.value} for row in self.rows]
        return json.dumps({"engine": self.engine, "seconds": self.seconds, "sessions": rows}, indent=2) + "\n"

    def write(self, path: Path) -> None:
        """Write the report to ``path`` (JSON for ``.json``, CSV otherwise), atomically."""
        text = self.to_json() if path.suffix.lower() == ".json" else self.to_csv()
        write_bytes_atomic(path, text.encode("utf-8"))


_PROCESSED = (SessionStatus.COMPLETE, SessionStatus.DEGRADED)
