"""Qt tests run on the xcb platform (pytest-xvfb provides the X server): the GL view needs GLX.

No test can wait on a dialog: every modal dialog the application could open (the
QMessageBox functions, QFileDialog's and QInputDialog's getters, ``QDialog.exec``) is
replaced for every test by a stand-in that records it and fails the test, unless the
test answers it itself (it patches the same function after this fixture did). A test
that expects a dialog says so by patching it (``monkeypatch.setattr(QMessageBox,
"critical", ...)``) or with :func:`answer_dialogs`.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")

from PySide6.QtWidgets import QDialog, QFileDialog, QInputDialog, QMessageBox

MESSAGE_BOXES = ("critical", "warning", "information", "question", "about", "aboutQt")
FILE_DIALOGS = (
    "getOpenFileName",
    "getOpenFileNames",
    "getSaveFileName",
    "getExistingDirectory",
    "getOpenFileUrl",
    "getSaveFileUrl",
    "getExistingDirectoryUrl",
)
INPUT_DIALOGS = ("getText", "getInt", "getDouble", "getItem", "getMultiLineText")


class UnexpectedDialogError(AssertionError):
    """A dialog would have opened (and waited for a user) in a test that did not answer it."""


@pytest.fixture(autouse=True)
def unexpected_dialogs(monkeypatch: pytest.MonkeyPatch) -> Any:
    """Fail the test where a dialog it did not answer would open."""
    opened: list[str] = []

    def refuse(name: str) -> Callable[..., Any]:
        def stand_in(*args: Any, **_kwargs: Any) -> Any:
            texts = [a for a in args if isinstance(a, str)]
            opened.append(f"{name}{tuple(texts)}")
            raise UnexpectedDialogError(f"a test opened {name}{tuple(texts)} without answering it")

        return stand_in

    for name in MESSAGE_BOXES:
        monkeypatch.setattr(QMessageBox, name, staticmethod(refuse(f"QMessageBox.{name}")))
    for name in FILE_DIALOGS:
        monkeypatch.setattr(QFileDialog, name, staticmethod(refuse(f"QFileDialog.{name}")))
    for name in INPUT_DIALOGS:
        monkeypatch.setattr(QInputDialog, name, staticmethod(refuse(f"QInputDialog.{name}")))
    for cls in (QDialog, QMessageBox, QFileDialog, QInputDialog):
        monkeypatch.setattr(cls, "exec", refuse(f"{cls.__name__}.exec"))
    yield opened
    # an exception raised in a Qt slot may have been swallowed: fail here too
    assert not opened, f"dialogs opened without an answer: {opened}"


@pytest.fixture
def answer_dialogs(monkeypatch: pytest.MonkeyPatch) -> Callable[..., list[tuple[str, str]]]:
    """``answer_dialogs(question=QMessageBox.StandardButton.Yes)``: answer the message
    boxes named; returns the list of (title, text) they were shown with."""

    def answer(**answers: Any) -> list[tuple[str, str]]:
        shown: list[tuple[str, str]] = []
        for name, reply in answers.items():

            def stand_in(
                _parent: Any, title: str, text: str, *_a: Any, _reply: Any = reply, **_k: Any
            ) -> Any:
                shown.append((title, text))
                return _reply

            monkeypatch.setattr(QMessageBox, name, staticmethod(stand_in))
        return shown

    return answer
