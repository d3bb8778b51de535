"""The ``handle-app`` command line."""
