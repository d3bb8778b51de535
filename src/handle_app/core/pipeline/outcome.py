"""How one frame set's processing ended, as its output file says it.

A module of its own so that the readers of the results (the results index, the
exports, the viewer) need not import the processing runner and what it imports.
"""

from __future__ import annotations

from enum import StrEnum

from handle_app.core.session.output import HandConfiguration


class FrameOutcome(StrEnum):
    """How one frame set ended."""

    COMPLETE = "complete"  # every chain reconstructed
    DEGRADED = "degraded"  # a base frame, but some chains short or missing
    FAILED = "failed"  # no hand configuration (unreadable images, no wrist fixture)


def outcome_of(config: HandConfiguration) -> FrameOutcome:
    """Complete, degraded or failed."""
    if config.base_frame is None:
        return FrameOutcome.FAILED
    return FrameOutcome.COMPLETE if config.model_complete else FrameOutcome.DEGRADED


__all__ = ["FrameOutcome", "outcome_of"]
