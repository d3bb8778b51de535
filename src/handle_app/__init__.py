"""handle-app: hand pose reconstruction with three cameras and a glove of coloured markers."""

__version__ = "0.1.0"
