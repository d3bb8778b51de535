"""The viewer tab on a session, shown as the Qt tests need it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.viewer_tab import ViewerTab


def shown_viewer_tab(qtbot: Any, session: Path) -> ViewerTab:
    """A 1200 x 800 viewer tab on a new model of ``session``, shown and exposed."""
    model = SessionModel()
    model.open(session)
    tab = ViewerTab(model)
    qtbot.addWidget(tab)
    tab.resize(1200, 800)
    tab.show()
    qtbot.waitExposed(tab)
    return tab
