"""Hook specifications of trackcore's plugins (pluggy project "trackcore").

A plugin is a module named by an entry point in the group ``trackcore``::

    [project.entry-points.trackcore]
    mywalk = "mypackage.mywalk"

and implements any of the hooks below with ``@trackcore.plugins.hookimpl``.
The built-in generators, devices and formats are registered the same way.
"""

from collections.abc import Callable

import pluggy

from trackcore.device import DaemonOptions

hookspec = pluggy.HookspecMarker("trackcore")


@hookspec
def trackcore_generators() -> list[type]:
    """Return a list of generator classes to register.

    A generator class has a ``name`` (str), a ``params`` schema (a
    :class:`trackcore.params.Schema`), and the methods ``reset(hierarchy, **params)``,
    ``step(t, dt, inputs) -> values`` (or ``(values, velocities)``) and
    ``set(**params)``; after ``reset`` its ``dofs`` names the DOFs it drives.
    """


@hookspec
def trackcore_devices() -> list[type]:
    """Return a list of input device classes to register.

    A device class (:class:`trackcore.device.DeviceClass`) has a ``name``, ``probe(config)``
    returning the :class:`trackcore.device.DeviceSpec` of what is connected, and ``open(spec,
    config)`` returning an open device: its ``identity``, a non-blocking ``read(timeout)``
    yielding :class:`trackcore.input.InputEvent`, and ``close()``. The device daemon opens
    every registered class's devices alike.
    """


@hookspec
def trackcore_formats() -> list[type]:
    """Return a list of file format classes to register.

    A format class has ``name``, ``extensions`` (e.g. ``(".bvh",)``), and
    ``read(path) -> Motion`` and/or ``write(path, motion, **options)``.
    """


@hookspec(firstresult=True)
def trackcore_device_daemon() -> Callable[[DaemonOptions], int]:
    """Return the device daemon's entry point, ``serve(options) -> int``, for ``track devices``.

    ``options`` is a :class:`trackcore.device.DaemonOptions`. The daemon's own plugin
    (``trackcore_devices.service``) provides it, so ``trackcore`` reaches the daemon without
    importing ``devices``; the first plugin that answers wins.
    """
