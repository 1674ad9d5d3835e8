"""Hook specifications of trackcore's plugins (pluggy project "trackcore").

A plugin is a module named by an entry point in the group ``trackcore``::

    [project.entry-points.trackcore]
    mywalk = "mypackage.mywalk"

and implements any of the hooks below with ``@trackcore.plugins.hookimpl``.
The built-in generators, devices and formats are registered the same way.
"""

import pluggy

hookspec = pluggy.HookspecMarker("trackcore")


@hookspec
def trackcore_generators():
    """Return a list of generator classes to register.

    A generator class has a ``name`` (str), a ``params`` schema (a
    :class:`trackcore.params.Schema`), and the methods ``reset(hierarchy, **params)``,
    ``step(t, dt, inputs) -> values`` (or ``(values, velocities)``) and
    ``set(**params)``; after ``reset`` its ``dofs`` names the DOFs it drives.
    """


@hookspec
def trackcore_devices():
    """Return a list of input device classes to register.

    A device class has a ``name``, ``probe()`` (what is connected), ``open(spec)``,
    a non-blocking ``read()`` yielding :class:`trackcore.input.InputEvent`, and ``close()``.
    """


@hookspec
def trackcore_formats():
    """Return a list of file format classes to register.

    A format class has ``name``, ``extensions`` (e.g. ``(".bvh",)``), and
    ``read(path) -> Motion`` and/or ``write(path, motion, **options)``.
    """


@hookspec(firstresult=True)
def trackcore_device_daemon():
    """Return the device daemon's entry point, ``serve(args) -> int``, for ``track devices``.

    The built-in device plugins provide it, so ``trackcore`` reaches the daemon without
    importing ``devices``; the first plugin that answers wins.
    """
