"""Builds the pluggy plugin manager: built-ins first, then the ``hydrosph`` entry points.

Environment variables:

``HYDROSPH_DISABLE_PLUGIN_AUTOLOAD=1``
    do not load third-party plugins from entry points.
``HYDROSPH_BLOCK_PLUGINS=name1,name2``
    skip these plugins (built-in module names or entry-point names).
"""

from __future__ import annotations

import importlib
import os
from functools import lru_cache

import pluggy

from . import hookspecs
from .errors import PluginError
from .registry import Registry

hookimpl = pluggy.HookimplMarker("hydrosph")

def builtin_plugins() -> list[str]:
    """Every module under ``hydrosph.plugins`` that implements a hook, in name order.

    Built-ins register exactly as a third-party plugin would; a new physics file dropped into
    plugins/ is found without editing the framework.
    """
    import pkgutil

    import hydrosph.plugins as root

    names = []
    for info in pkgutil.walk_packages(root.__path__, prefix="hydrosph.plugins."):
        if not info.ispkg:
            names.append(info.name)
    return sorted(names)


REGISTER_HOOKS = (
    "hydrosph_register_kernels",
    "hydrosph_register_integrators",
    "hydrosph_register_materials",
    "hydrosph_register_terms",
    "hydrosph_register_cases",
)


def make_plugin_manager(extra_plugins=(), autoload: bool | None = None) -> pluggy.PluginManager:
    pm = pluggy.PluginManager("hydrosph")
    pm.add_hookspecs(hookspecs)
    blocked = {b.strip() for b in os.environ.get("HYDROSPH_BLOCK_PLUGINS", "").split(",") if b.strip()}
    for modname in builtin_plugins():
        if modname in blocked or modname.rsplit(".", 1)[-1] in blocked:
            continue
        module = importlib.import_module(modname)
        if any(name.startswith("hydrosph_") for name in vars(module)):
            pm.register(module, name=modname)
    for plugin in extra_plugins:
        pm.register(plugin)
    if autoload is None:
        autoload = not os.environ.get("HYDROSPH_DISABLE_PLUGIN_AUTOLOAD")
    if autoload:
        for name in blocked:
            pm.set_blocked(name)
        pm.load_setuptools_entrypoints("hydrosph")
    pm.check_pending()
    return pm


def build_registry(pm: pluggy.PluginManager) -> Registry:
    reg = Registry()
    for hook_name in REGISTER_HOOKS:
        hook = getattr(pm.hook, hook_name)
        for impl in reversed(hook.get_hookimpls()):  # registration order
            reg.current_plugin = pm.get_name(impl.plugin) or repr(impl.plugin)
            try:
                impl.function(registry=reg)
            except PluginError:
                raise
            except Exception as exc:  # a broken plugin must say who it is
                raise PluginError(f"plugin '{reg.current_plugin}' failed in {hook_name}: {exc}") from exc
    reg.current_plugin = "?"
    reg.check_fields()
    return reg


@lru_cache(maxsize=1)
def default_registry() -> tuple[pluggy.PluginManager, Registry]:
    """The process-wide plugin manager and registry (built once, on first use)."""
    pm = make_plugin_manager()
    return pm, build_registry(pm)
