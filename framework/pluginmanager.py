"""Builds the pluggy plugin manager: built-ins first, then the ``hydrosph`` entry points.

Environment variables:

``HYDROSPH_DISABLE_PLUGIN_AUTOLOAD=1``
    do not load third-party plugins from entry points.
``HYDROSPH_BLOCK_PLUGINS=name1,name2``
    skip these plugins (built-in module names or entry-point names).
"""

from __future__ import annotations

import difflib
import importlib
import importlib.metadata
import os
from functools import lru_cache

import pluggy

from . import hookspecs
from .errors import PluginError
from .registry import Registry

hookimpl = pluggy.HookimplMarker("hydrosph")

def builtin_plugins() -> list[str]:
    """Every module under ``hydrosph.plugins``, in name order (those defining a ``hydrosph_*``
    hook are registered by :func:`make_plugin_manager`).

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


def _blocked() -> set[str]:
    return {b.strip() for b in os.environ.get("HYDROSPH_BLOCK_PLUGINS", "").split(",")
            if b.strip()}


def make_plugin_manager(extra_plugins=(), autoload: bool | None = None) -> pluggy.PluginManager:
    """Hook specs, then the built-ins, ``extra_plugins``, the ``hydrosph`` entry points (unless
    ``autoload`` is False or ``HYDROSPH_DISABLE_PLUGIN_AUTOLOAD`` is set), then a check that
    every ``hydrosph_*`` function of every plugin is a known hook."""
    pm = pluggy.PluginManager("hydrosph")
    pm.add_hookspecs(hookspecs)
    blocked = _blocked()
    for modname in builtin_plugins():
        if modname in blocked or modname.rsplit(".", 1)[-1] in blocked:
            continue
        module = importlib.import_module(modname)
        if any(name.startswith("hydrosph_") for name in vars(module)):
            _register(pm, module, modname)
    for plugin in extra_plugins:
        _register(pm, plugin, None)
    if autoload is None:
        autoload = not os.environ.get("HYDROSPH_DISABLE_PLUGIN_AUTOLOAD")
    if autoload:
        _load_entry_points(pm, blocked)
    _check_hooks(pm)
    return pm


def _register(pm: pluggy.PluginManager, plugin, name: str | None) -> None:
    try:
        pm.register(plugin, name=name)
    except pluggy.PluginValidationError as exc:  # a known hook with the wrong arguments
        raise PluginError(f"plugin '{name or _label(plugin)}': {_wrong_arguments(plugin, exc)}"
                          ) from None


def _wrong_arguments(plugin, exc) -> str:
    """One line: which hook has which arguments, and what the hook takes."""
    import inspect

    for hook in (n for n in vars(hookspecs) if n.startswith("hydrosph_")):
        fn = getattr(plugin, hook, None)
        if fn is None:
            continue
        spec = list(inspect.signature(getattr(hookspecs, hook)).parameters)
        got = [p for p in inspect.signature(fn).parameters if p != "self"]
        if set(got) - set(spec):
            return (f"{hook}({', '.join(got)}) has argument(s) "
                    f"{', '.join(sorted(set(got) - set(spec)))}; the hook takes "
                    f"({', '.join(spec)})")
    return " ".join(str(exc).split())


def _label(plugin) -> str:
    return getattr(plugin, "__name__", None) or type(plugin).__name__


def plugin_name(pm: pluggy.PluginManager, plugin) -> str:
    """The plugin's registered name; for an object registered without one (pluggy names it by
    its id) the name of its module or class."""
    name = pm.get_name(plugin) or ""
    return _label(plugin) if not name or name.isdigit() else name


def _load_entry_points(pm: pluggy.PluginManager, blocked: set[str]) -> None:
    """Import each entry point of the ``hydrosph`` group; a failure is one line naming it."""
    for ep in importlib.metadata.entry_points(group="hydrosph"):
        if ep.name in blocked or pm.get_plugin(ep.name) is not None:
            continue
        dist = getattr(getattr(ep, "dist", None), "name", "?")
        try:
            plugin = ep.load()
        except Exception as exc:
            raise PluginError(
                f"plugin '{ep.name}' (entry point '{ep.value}' of the package '{dist}') "
                f"failed to import: {type(exc).__name__}: {exc}; fix or uninstall that package, "
                f"or skip it with HYDROSPH_BLOCK_PLUGINS={ep.name}") from None
        _register(pm, plugin, ep.name)


def _check_hooks(pm: pluggy.PluginManager) -> None:
    """Every ``hydrosph_*`` function of a plugin must be a hook of hydrosph.hookspecs (a misspelt
    hook would otherwise never be called)."""
    known = [n for n in vars(hookspecs) if n.startswith("hydrosph_")]
    for plugin in pm.get_plugins():
        for name in dir(plugin):
            if name.startswith("hydrosph_") and name not in known and callable(
                    getattr(plugin, name, None)):
                close = difflib.get_close_matches(name, known, n=1)
                hint = f"did you mean '{close[0]}'? " if close else ""
                raise PluginError(
                    f"plugin '{plugin_name(pm, plugin)}' defines '{name}', which is not a hydrosph "
                    f"hook; {hint}the hooks are: {', '.join(known)}")
    _check_pending(pm, known)


def _check_pending(pm: pluggy.PluginManager, known: list[str]) -> None:
    """A ``@hydrosph.hookimpl`` function whose name is no hook (``register_terms``): one line
    naming the plugin, the function and the closest hook."""
    for name in list(vars(pm.hook)):
        caller = getattr(pm.hook, name)
        if name.startswith("_") or caller.has_spec():
            continue
        for impl in caller.get_hookimpls():
            if impl.optionalhook:
                continue
            close = difflib.get_close_matches(name, known, n=1, cutoff=0.5) or \
                difflib.get_close_matches(f"hydrosph_{name}", known, n=1)
            hint = f"did you mean '{close[0]}'? " if close else ""
            raise PluginError(
                f"plugin '{plugin_name(pm, impl.plugin)}' marks '{name}' with @hydrosph.hookimpl, "
                f"but it is not a hydrosph hook; {hint}the hooks are: {', '.join(known)}")
    pm.check_pending()


def build_registry(pm: pluggy.PluginManager) -> Registry:
    """Call every register hook with one :class:`Registry`; then check its fields and note
    the plugins that registered nothing (``Registry.silent_plugins``)."""
    reg = Registry()
    added: dict[int, int] = {}  # id(plugin) -> objects it registered
    for hook_name in REGISTER_HOOKS:
        hook = getattr(pm.hook, hook_name)
        for impl in hook.get_hookimpls():  # registration order: built-ins, then entry points
            reg.current_plugin = plugin_name(pm, impl.plugin)
            before = reg.size()
            try:
                impl.function(registry=reg)
            except PluginError:
                raise
            except Exception as exc:  # a broken plugin must say who it is
                raise PluginError(f"plugin '{reg.current_plugin}' failed in {hook_name}: {exc}") from exc
            added[id(impl.plugin)] = added.get(id(impl.plugin), 0) + reg.size() - before
    reg.current_plugin = "?"
    reg.check_fields()
    reg.silent_plugins = _silent(pm, added)
    return reg


def _silent(pm: pluggy.PluginManager, added: dict[int, int]) -> list[str]:
    """Plugins that registered no object and implement no observer hook: pluggy found no
    ``@hydrosph.hookimpl`` function in them (undecorated, or under another name), or their
    register hooks added nothing."""
    out = []
    for plugin in pm.get_plugins():
        hooks = {caller.name for caller in pm.get_hookcallers(plugin) or ()}
        if not added.get(id(plugin)) and not hooks - set(REGISTER_HOOKS):
            out.append(plugin_name(pm, plugin))
    return out


def registry_or_default(registry: Registry | None = None) -> Registry:
    """``registry``, or the process-wide one of the installed plugins."""
    return default_registry()[1] if registry is None else registry


@lru_cache(maxsize=1)
def default_registry() -> tuple[pluggy.PluginManager, Registry]:
    """The process-wide plugin manager and registry (built once, on first use)."""
    pm = make_plugin_manager()
    return pm, build_registry(pm)
