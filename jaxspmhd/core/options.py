"""Typed options with valid ranges and a one-line help each, as jax-cfd's validation
problems declare theirs: a problem's options, the options every problem shares, each
scheme's options and the physical parameters are all :class:`Option` values, so the
command line (``--set key=value``) and ``build_setup(**overrides)`` parse and check
every value the same way, and ``jaxspmhd list PROBLEM`` prints them."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from jaxspmhd.core.errors import InputError

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


@dataclass(frozen=True)
class Option:
    """One option: its type (bool, int, float or str), default, help line and valid
    values: a range ``low``/``high`` (each inclusive unless ``low_open``/``high_open``)
    or a tuple of ``choices``; ``multiple_of`` for lattice counts that must be even."""

    kind: type
    default: Any
    help: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple | None = None
    multiple_of: int | None = None

    def valid_values(self) -> str:
        """The valid values in words, e.g. ``float > 0`` or ``one of cells, tree``."""
        if self.choices is not None:
            return "one of " + ", ".join(str(c) for c in self.choices)
        parts = [self.kind.__name__]
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        if self.multiple_of:
            parts.append(f"multiple of {self.multiple_of}")
        return " ".join(parts[:1]) + (" " + ", ".join(parts[1:]) if parts[1:] else "")

    def parse(self, name: str, value: Any) -> Any:
        """``value`` (a string from the command line, a Python or numpy scalar, or an
        array for a physical parameter) as this option's type, checked against its
        range; an :class:`InputError` names the option, the value and the range."""
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, bytes):
            value = value.decode()
        try:
            parsed = self._convert(value)
        except (TypeError, ValueError):
            raise InputError(
                f"option {name}={value!r}: expected {self.valid_values()}"
            ) from None
        self.check(name, parsed)
        return parsed

    def _convert(self, value: Any) -> Any:
        if self.kind is bool:
            if isinstance(value, bool):
                return value
            if isinstance(value, str) and value.strip().lower() in _TRUE + _FALSE:
                return value.strip().lower() in _TRUE
            if isinstance(value, int) and value in (0, 1):
                return bool(value)
            raise ValueError
        if self.kind is int:
            if isinstance(value, bool):
                raise ValueError
            if isinstance(value, float):
                if not value.is_integer():
                    raise ValueError
                return int(value)
            return int(str(value).strip()) if isinstance(value, str) else int(value)
        if self.kind is float:
            if isinstance(value, bool):
                raise ValueError
            if isinstance(value, str):
                return float(value.strip())
            if np.ndim(value) > 0:  # a batch or array of a physical parameter
                return np.asarray(value, dtype=np.float64)
            return float(value)
        return str(value).strip()

    def check(self, name: str, value: Any) -> None:
        """Raise :class:`InputError` unless ``value`` is one of the valid values."""
        bad = (
            f"option {name}={_show(value)} is out of range: expected {self.valid_values()}"
        )
        if self.choices is not None:
            if value not in self.choices:
                raise InputError(bad)
            return
        if self.kind in (int, float):
            values = np.atleast_1d(np.asarray(value, dtype=np.float64))
            if not np.all(np.isfinite(values)):
                raise InputError(bad)
            if self.low is not None and np.any(
                values <= self.low if self.low_open else values < self.low
            ):
                raise InputError(bad)
            if self.high is not None and np.any(
                values >= self.high if self.high_open else values > self.high
            ):
                raise InputError(bad)
            if self.multiple_of and np.any(values % self.multiple_of != 0):
                raise InputError(bad)


def _show(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return np.array2string(value, separator=",", threshold=8)
    return repr(value)


def option(kind: type, default: Any, help: str, **valid: Any) -> Any:
    """A dataclass field carrying its :class:`Option` (``valid``: low, high, low_open,
    high_open, choices, multiple_of)."""
    spec = Option(kind, default, help, **valid)
    return dataclasses.field(default=default, metadata={"option": spec})


def options_of(cls) -> dict[str, Option]:
    """The :class:`Option` of every field of the options dataclass ``cls``."""
    return {
        f.name: f.metadata["option"]
        for f in dataclasses.fields(cls)
        if "option" in f.metadata
    }


def with_defaults(specs: Mapping[str, Option], defaults: Mapping[str, Any]) -> dict:
    """``specs`` with the defaults of the names in ``defaults`` replaced."""
    out = dict(specs)
    for name, value in defaults.items():
        out[name] = dataclasses.replace(out[name], default=value)
    return out


def parse_options(
    specs: Mapping[str, Option], overrides: Mapping[str, Any], where: str
) -> dict[str, Any]:
    """Every option of ``specs`` at its default or its parsed override; an unknown name
    is an :class:`InputError` that lists the valid ones (``where`` names the owner)."""
    unknown = sorted(set(overrides) - set(specs))
    if unknown:
        raise InputError(
            f"unknown option(s) {', '.join(unknown)} for {where}; valid options: "
            f"{', '.join(sorted(specs))}"
        )
    values = {name: spec.default for name, spec in specs.items()}
    for name, value in overrides.items():
        values[name] = specs[name].parse(name, value)
    return values


def describe(specs: Mapping[str, Option]) -> list[str]:
    """One line per option: name, default, valid values and help."""
    width = max((len(n) for n in specs), default=0)
    return [
        f"{name:<{width}}  = {_show(spec.default):<12} ({spec.valid_values()}) {spec.help}"
        for name, spec in specs.items()
    ]


def parse_assignments(pairs: list[str], flag: str = "--set") -> dict[str, str]:
    """``["key=value", ...]`` from the command line as a dict (dashes in a key become
    underscores); a pair without "=" is an :class:`InputError` naming ``flag``."""
    out = {}
    for pair in pairs:
        if "=" not in pair:
            raise InputError(f"{flag} expects key=value, got {pair!r}")
        key, value = pair.split("=", 1)
        out[key.strip().replace("-", "_")] = value.strip()
    return out
