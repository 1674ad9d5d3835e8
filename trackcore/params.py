"""Typed parameter schemas for generators: defaults, ranges, units, validation, parsing.

A :class:`Schema` is a tuple of :class:`Param`. It turns what a person writes (``k=v``
strings on the command line, a TOML or JSON file, keyword arguments from Python) into a
dict of typed values, or raises one :class:`~trackcore.errors.ParameterError` that says
which parameter, what was given and what is allowed::

    SCHEMA = Schema(
        Param("rv", float, 1.0, low=0, high=3, low_open=True, unit="1/s",
              help="normalized velocity V / Ht"),
        Param("path", str, "straight", help="straight, circle:R or x,z;x,z..."),
    )
    SCHEMA.validate({"rv": "2.5"})      # {"rv": 2.5, "path": "straight"}
    SCHEMA.parse(["rv=4"])              # ParameterError: rv = 4: must be in (0, 3] (...)

Types: ``float``, ``int``, ``bool``, ``str`` and ``tuple`` (a vector of floats, written
``x,y,z`` on the command line, with an optional fixed ``length``). A parameter whose
default is None is optional: it stays None unless given.
"""

import difflib
import json
import math
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

from trackcore.errors import ParameterError

_TYPES = (float, int, bool, str, tuple)
_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


@dataclass(frozen=True)
class Param:
    """One parameter: name, type, default, optional range (closed unless *_open), unit, choices, help."""

    name: str
    type: type = float
    default: object = None
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    choices: tuple | None = None
    length: int | None = None
    help: str = ""

    def __post_init__(self):
        if self.type not in _TYPES:
            raise TypeError(f"parameter {self.name!r}: type must be one of float, int, bool, str, tuple")
        if self.default is not None:
            object.__setattr__(self, "default", self.coerce(self.default))

    # -- description ------------------------------------------------------------------
    @property
    def type_name(self) -> str:
        return "vector" if self.type is tuple else self.type.__name__

    def range_text(self) -> str:
        """The allowed values as a person reads them: ``(0, 3]``, ``>= 0``, ``one of a, b``."""
        if self.choices:
            return "one of " + ", ".join(str(c) for c in self.choices)
        if self.low is None and self.high is None:
            return ""
        if self.low is None:
            return f"{'<' if self.high_open else '<='} {self.high:g}"
        if self.high is None:
            return f"{'>' if self.low_open else '>='} {self.low:g}"
        return f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}{')' if self.high_open else ']'}"

    def describe(self) -> dict:
        """Plain data for ``track plugins --json`` and documentation."""
        default = list(self.default) if isinstance(self.default, tuple) else self.default
        return {"name": self.name, "type": self.type_name, "default": default, "unit": self.unit,
                "range": self.range_text(), "help": self.help}

    # -- validation -------------------------------------------------------------------
    def _fail(self, value, why):
        shown = f"{value:g}" if isinstance(value, float) else repr(value)
        about = "; ".join(x for x in (self.help, self.unit and f"in {self.unit}") if x)
        raise ParameterError(f"{self.name} = {shown}: {why}" + (f" ({about})" if about else ""))

    def coerce(self, value: object) -> object:
        """``value`` (typed, or a string from the command line) as this parameter's type, checked."""
        if value is None:
            return None
        if self.type is tuple:
            return self._check_vector(self._vector(value))
        if isinstance(value, str) and self.type is not str:
            value = self._from_text(value)
        if self.type is bool:
            if not isinstance(value, bool):
                self._fail(value, "expected true or false")
        elif self.type is int:
            if (isinstance(value, bool) or not isinstance(value, (int, float))
                    or not math.isfinite(value) or value != int(value)):
                self._fail(value, "expected a whole number")
            value = int(value)
        elif self.type is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                self._fail(value, "expected a number")
            value = float(value)
            if not math.isfinite(value):
                self._fail(value, "expected a finite number" + (f" in {self.range_text()}" if self.range_text() else ""))
        elif not isinstance(value, str):
            self._fail(value, "expected text")
        return self._check(value)

    def _from_text(self, text):
        text = text.strip()
        if self.type is bool:
            if text.lower() in _TRUE:
                return True
            if text.lower() in _FALSE:
                return False
            self._fail(text, "expected true or false")
        try:
            return int(text) if self.type is int else float(text)
        except ValueError:
            self._fail(text, "expected a whole number" if self.type is int else "expected a number")

    def _vector(self, value):
        items = value.split(",") if isinstance(value, str) else value
        try:
            vector = tuple(float(x) for x in items)
        except (TypeError, ValueError):
            self._fail(value, "expected numbers separated by commas")
        if not all(math.isfinite(x) for x in vector):
            self._fail(value, "expected finite numbers")
        return vector

    def _check_vector(self, vector):
        if self.length is not None and len(vector) != self.length:
            self._fail(",".join(f"{x:g}" for x in vector), f"expected {self.length} numbers")
        for x in vector:
            self._check(x, shown=",".join(f"{v:g}" for v in vector))
        return vector

    def _check(self, value, shown=None):
        shown = value if shown is None else shown
        if self.choices is not None:
            if value not in self.choices:
                self._fail(shown, f"must be {self.range_text()}")
            return value
        if self.type is str or self.type is bool:
            return value
        below = self.low is not None and (value <= self.low if self.low_open else value < self.low)
        above = self.high is not None and (value >= self.high if self.high_open else value > self.high)
        if below or above:
            self._fail(shown, "must be " + ("in " if self.low is not None and self.high is not None else "")
                       + self.range_text())
        return value


class Schema:
    """An ordered set of :class:`Param`; validates dicts of values against them."""

    def __init__(self, *params):
        names = [p.name for p in params]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise TypeError(f"duplicate parameter(s): {', '.join(duplicates)}")
        self._params = {p.name: p for p in params}

    def __iter__(self):
        return iter(self._params.values())

    def __len__(self):
        return len(self._params)

    def __contains__(self, name):
        return name in self._params

    def __getitem__(self, name):
        try:
            return self._params[name]
        except KeyError:
            raise ParameterError(self._unknown(name)) from None

    def __add__(self, other):
        return Schema(*self, *other)

    def _unknown(self, name):
        close = difflib.get_close_matches(str(name), list(self._params), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        known = ", ".join(self._params) or "none"
        return f"unknown parameter {name!r}{hint}; known: {known}"

    def defaults(self) -> dict:
        """Every parameter at its default."""
        return {p.name: p.default for p in self}

    def validate(self, values: Mapping | None = None, base: Mapping | None = None) -> dict:
        """``base`` (default: the defaults) updated with ``values``, every value checked and typed."""
        out = dict(self.defaults() if base is None else base)
        for name, value in (values or {}).items():
            out[name] = self[name].coerce(value)
        return out

    def changes(self, values: Mapping) -> dict:
        """Only the given ``values``, checked and typed (for ``set(**params)`` on a running generator)."""
        return {name: self[name].coerce(value) for name, value in values.items()}

    def parse(self, assignments: Iterable[str] | None, base: Mapping | None = None) -> dict:
        """Validate ``k=v`` strings (the CLI's ``--param k=v``) on top of ``base``."""
        values = {}
        for text in assignments or ():
            name, sep, value = str(text).partition("=")
            if not sep or not name.strip():
                raise ParameterError(f"expected name=value, not {text!r}")
            values[name.strip()] = value
        return self.validate(values, base)

    def load(self, path: str | PathLike, table: str | None = None, base: Mapping | None = None) -> dict:
        """Validate the values of a TOML or JSON file (its top level, or its ``[table]``); errors name the file."""
        values = read_values(path, table)
        try:
            return self.validate(values, base)
        except ParameterError as error:
            raise ParameterError(f"{path}: {error}") from None

    def describe(self) -> list[dict]:
        """Plain data: one dict per parameter."""
        return [p.describe() for p in self]


def read_values(path, table=None):
    """The parameter values a TOML or JSON file holds (the top level, or one table of it)."""
    path = Path(path)
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(path.read_text(encoding="utf-8"))
        else:
            with open(path, "rb") as handle:
                data = tomllib.load(handle)
    except OSError as error:
        raise ParameterError(f"{path}: {error.strerror or error}") from None
    except (ValueError, tomllib.TOMLDecodeError) as error:
        raise ParameterError(f"{path}: not valid {'JSON' if path.suffix.lower() == '.json' else 'TOML'}: "
                             f"{error}") from None
    if table is not None:
        data = data.get(table, {}) if isinstance(data, dict) else None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: expected a table of name = value")
    return data
