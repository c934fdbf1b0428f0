"""Built-in cases (particle generators)."""
