"""Ask before a tab writes into the open session where that deserves a question."""

from __future__ import annotations

from PySide6.QtWidgets import QMessageBox, QWidget

from handle_app.core.session import Session
from handle_app.gui import session_actions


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
