"""The plugin manager: loads every entry point of the group ``trackcore`` through pluggy.

A plugin that fails to import is recorded in :func:`failures` with its error and
never stops the host.
"""

import functools
import importlib
from collections.abc import Iterable
from dataclasses import dataclass
from importlib.metadata import entry_points
from types import ModuleType

import pluggy

from trackcore import hookspecs

PROJECT = "trackcore"
hookimpl = pluggy.HookimplMarker(PROJECT)


@dataclass(frozen=True)
class Failure:
    """An entry point that could not be loaded."""

    name: str
    module: str
    error: str


@functools.cache
def _manager() -> tuple[pluggy.PluginManager, tuple[Failure, ...]]:
    manager = pluggy.PluginManager(PROJECT)
    manager.add_hookspecs(hookspecs)
    failed = []
    for point in sorted(entry_points(group=PROJECT), key=lambda p: p.name):
        try:
            module = importlib.import_module(point.value)
            manager.register(module, name=point.name)
        except Exception as error:  # a broken plugin is reported, never fatal
            failed.append(Failure(point.name, point.value, f"{type(error).__name__}: {error}"))
    return manager, tuple(failed)


def manager() -> pluggy.PluginManager:
    """The process-wide plugin manager, loaded on first use."""
    return _manager()[0]


def failures() -> tuple[Failure, ...]:
    """Entry points that failed to load, with their errors."""
    return _manager()[1]


def reload() -> None:
    """Forget the loaded plugins (tests that install a package call this)."""
    _manager.cache_clear()


def _by_name(hook_results: Iterable[list[type] | None]) -> dict[str, type]:
    found = {}
    for classes in hook_results:
        for cls in classes or ():
            found.setdefault(cls.name, cls)
    return found


def generators() -> dict[str, type]:
    """Registered generator classes by name."""
    return _by_name(manager().hook.trackcore_generators())


def devices() -> dict[str, type]:
    """Registered device classes by name."""
    return _by_name(manager().hook.trackcore_devices())


def formats() -> dict[str, type]:
    """Registered file format classes by name."""
    return _by_name(manager().hook.trackcore_formats())


@dataclass(frozen=True)
class DaemonPlugin:
    """A plugin answering ``trackcore_device_daemon``; ``in_use``: it is the one ``track devices`` runs."""

    name: str
    module: str
    in_use: bool


def device_daemons() -> list[DaemonPlugin]:
    """The plugins offering a device daemon, in the order pluggy asks them (the first answer wins)."""
    hook = manager().hook.trackcore_device_daemon
    found, answered = [], False
    for impl in reversed(hook.get_hookimpls()):  # pluggy calls the last registered first
        in_use = not answered and impl.function() is not None
        answered = answered or in_use
        module = impl.plugin.__name__ if isinstance(impl.plugin, ModuleType) else type(impl.plugin).__module__
        found.append(DaemonPlugin(impl.plugin_name, module, in_use))
    return found


def plugin_of(cls: type) -> str:
    """The name of the module a registered class comes from."""
    return cls.__module__
