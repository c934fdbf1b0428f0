"""Sample third-party hydrosph plugin (see docs/plugin-author.md)."""
