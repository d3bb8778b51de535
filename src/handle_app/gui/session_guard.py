"""Ask before a tab writes into the open session where that deserves a question, and hold the
session's writer lock while it does (a ``process`` or ``batch`` of it may be running)."""

from __future__ import annotations

from contextlib import AbstractContextManager

from PySide6.QtWidgets import QMessageBox, QWidget

from handle_app.core.session import Session
from handle_app.core.session.lock import session_lock
from handle_app.gui import session_actions


def session_writing(session: Session, what: str) -> AbstractContextManager[None]:
    """The session's writer lock while ``what`` ("the calibration") is saved into it.

    Raises:
        SessionBusyError: another run holds it ("being processed by pid N on host H; try again
            when it ends"); the tab shows it and writes nothing.
    """
    return session_lock(session.path, doing=f"written ({what})")


def confirm_session_write(parent: QWidget, session: Session, what: str) -> bool:
    """True where ``what`` may be saved into ``session``: nothing to warn of
    (:func:`session_actions.write_warning`), or the user said Save."""
    warning = session_actions.write_warning(session, what)
    if warning is None:
        return True
    answer = QMessageBox.question(
        parent,
        f"Save {what}",
        warning,
        QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Cancel,
        QMessageBox.StandardButton.Cancel,
    )
    return answer == QMessageBox.StandardButton.Save
