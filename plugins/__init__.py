"""Built-in physics of hydrosph, each module a pluggy plugin (see hydrosph.pluginmanager)."""
