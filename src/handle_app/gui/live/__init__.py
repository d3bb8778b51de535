"""live module of the application."""
