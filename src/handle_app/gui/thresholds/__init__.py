"""thresholds module of the application."""
