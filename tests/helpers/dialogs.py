"""Dialogs answered by the test, never left waiting."""

from __future__ import annotations

import pytest
from PySide6.QtWidgets import QMessageBox


def answer_questions(monkeypatch: pytest.MonkeyPatch, answer: QMessageBox.StandardButton) -> list[str]:
    """Every ``QMessageBox.question`` from now on returns ``answer``; the list collects their texts."""
    asked: list[str] = []

    def question(_parent: object, _title: str, text: str, *_args: object) -> QMessageBox.StandardButton:
        asked.append(text)
        return answer

    monkeypatch.setattr(QMessageBox, "question", staticmethod(question))
    return asked
