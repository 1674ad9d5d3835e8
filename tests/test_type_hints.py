"""Every callable of the public API (``trackcore.__all__``) has type hints on its parameters and its result."""

import importlib
import inspect
import typing

from numpy.typing import ArrayLike

import trackcore


def _callables():
    """(qualified name, function) for each public function, and each public method of a public class."""
    for module, names in trackcore._DEFINED_IN.items():
        for name in names:
            obj = getattr(importlib.import_module(module), name)
            if inspect.isclass(obj):
                if issubclass(obj, BaseException) and obj.__init__ is BaseException.__init__:
                    continue
                for attribute, member in vars(obj).items():
                    if isinstance(member, property):
                        member = member.fget
                    elif isinstance(member, (classmethod, staticmethod)):
                        member = member.__func__
                    if inspect.isfunction(member) and member.__qualname__ == f"{obj.__qualname__}.{attribute}" \
                            and (not attribute.startswith("_") or attribute in ("__init__", "__call__")):
                        yield f"{module}.{name}.{attribute}", member
            elif inspect.isfunction(obj):
                yield f"{module}.{name}", obj


def test_every_public_function_and_method_has_type_hints_that_resolve():
    public = {name: getattr(trackcore, name) for name in trackcore.__all__}  # what TYPE_CHECKING imports name
    public["ArrayLike"] = ArrayLike
    checked, missing = 0, []
    for name, function in _callables():
        try:
            hints = typing.get_type_hints(function, localns=public)  # every hint names something that exists
        except NameError as error:
            missing.append(f"{name}: {error}")
            continue
        parameters = [p.name for p in inspect.signature(function).parameters.values()
                      if p.name not in ("self", "cls") and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
        wanted = parameters + ([] if function.__name__ == "__init__" else ["return"])
        missing += [f"{name}: {what}" for what in wanted if what not in hints]
        checked += 1
    assert checked > 60 and not missing, "\n".join(missing)
