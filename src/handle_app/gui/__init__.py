"""The Qt application (PySide6): one module per tab, one per custom widget.

The GUI binds to the core's models and calls the core's functions; it computes
nothing of its own.
"""
