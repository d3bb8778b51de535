"""calibration module of the application."""
