"""The core never imports Qt or OpenGL (the GUI binds to it, never the other way), and
processing never imports the renderer (``core.synth``)."""

from __future__ import annotations

import pkgutil
import subprocess
import sys
from pathlib import Path

import handle_app.core

FORBIDDEN = ("PySide6", "OpenGL", "handle_app.gui", "handle_app.cli")


def test_core_imports_no_qt_or_opengl() -> None:
    modules = [m.name for m in pkgutil.walk_packages(handle_app.core.__path__, "handle_app.core.")]
    assert "handle_app.core.session.session" in modules
    code = (
        "import importlib, sys\n"
        f"for name in {modules!r}:\n"
        "    importlib.import_module(name)\n"
        f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {FORBIDDEN!r} "
        f"or any(m.startswith(f) for f in {FORBIDDEN!r}))\n"
        "print(','.join(bad))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == ""


def test_import_linter_contract() -> None:
    lint_imports = Path(sys.executable).parent / "lint-imports"
    result = subprocess.run(
        [str(lint_imports)], capture_output=True, text=True, cwd=Path(__file__).parents[1], check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "2 kept, 0 broken" in result.stdout
