"""Metadata as read-only plain data: what a sequence, a motion or a hierarchy carries besides its arrays.

Metadata goes into files and bus messages as it is, so it holds plain data only: None,
booleans, numbers, strings, lists and maps with string keys (numpy scalars and arrays
become their plain values). Anything else (a Sequence, a path object, an open file) is
refused when the object is built, naming the key, rather than failing when it is written:
an EditError wherever the metadata is (a sequence's, a motion's, a hierarchy's, a camera's).
The maps and lists are read-only subclasses of dict and list, so JSON and msgpack write
them as they are and ``dict(meta)`` gives an ordinary copy to build the next one from.
"""

import numpy as np

from trackcore.errors import EditError


def _refuse(self, *args, **kwargs):
    raise TypeError(f"{type(self).__name__} is read-only: build a new one (dict(meta) is a mutable copy)")


class FrozenDict(dict):
    """A dict that refuses every change."""

    __setitem__ = __delitem__ = __ior__ = clear = pop = popitem = setdefault = update = _refuse

    def __reduce__(self):
        return FrozenDict, (dict(self),)


class FrozenList(list):
    """A list that refuses every change."""

    __setitem__ = __delitem__ = __iadd__ = __imul__ = append = clear = extend = insert = pop = remove = \
        reverse = sort = _refuse

    def __reduce__(self):
        return FrozenList, (list(self),)


_SCALARS = frozenset((type(None), bool, int, float, str))  # plain as they are: no path to name for them


def frozen(value, where="meta"):
    """``value`` as read-only plain data, or an EditError naming the first part that is not plain data."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.generic):
        return frozen(value.item(), where)
    if isinstance(value, np.ndarray):
        return frozen(value.tolist(), where)
    if isinstance(value, dict):
        for key in value:
            if not isinstance(key, str):
                raise EditError(f"{where}: key {key!r} is not a string")
        return FrozenDict({key: item if type(item) in _SCALARS else frozen(item, f"{where}[{key!r}]")
                           for key, item in value.items()})
    if isinstance(value, (list, tuple)):
        return FrozenList(item if type(item) in _SCALARS else frozen(item, f"{where}[{k}]")
                          for k, item in enumerate(value))
    raise EditError(f"{where}: a {type(value).__name__} is not plain data (numbers, strings, lists, maps)")


def frozen_map(value, where="meta"):
    """Metadata proper: a map (None for an empty one) as read-only plain data."""
    if value is None:
        return FrozenDict()
    if not isinstance(value, dict):
        raise EditError(f"{where}: expected a map of names to plain data, not a {type(value).__name__}")
    return frozen(value, where)
