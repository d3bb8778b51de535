"""recording module of the application."""
