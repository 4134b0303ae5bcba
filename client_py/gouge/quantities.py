"""Numbers typed by a person, with or without a unit: ``3.2MPa``, ``10ms``,
``0.3e-3`` (nondimensional), ``200t0``.

A value without a unit is nondimensional (E, t0, d̄/t0, d̄), as everywhere in
the protocol; a value with a unit is converted with the running scene's
``Units`` (``Client.info().units``). ``parse`` only reads the text; the
conversion needs the scene and happens in ``to_nondimensional``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Optional

from gouge.types import Units

# kind -> {unit text: (SI factor of the unit, name of the SI base unit)}; the
# nondimensional unit of each kind has factor None (taken as is).
_UNITS = {
    "stress": {"E": None, "Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "bar": 1e5},
    "time": {"t0": None, "s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9,
             "min": 60.0, "h": 3600.0},
    "velocity": {"d/t0": None, "m/s": 1.0, "mm/s": 1e-3, "um/s": 1e-6, "µm/s": 1e-6},
    "length": {"d": None, "m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6},
}
_ND_NAME = {"stress": "E", "time": "t0", "velocity": "d̄/t0", "length": "d̄"}
_SI_NAME = {"stress": "Pa", "time": "s", "velocity": "m/s", "length": "m"}
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$")


@dataclass(frozen=True)
class Quantity:
    """A typed value: ``number`` in ``unit`` (None: nondimensional, no unit given)."""

    kind: str
    number: float
    unit: Optional[str]
    text: str

    @property
    def has_si_unit(self) -> bool:
        return self.unit is not None and _UNITS[self.kind][self.unit] is not None

    def to_nondimensional(self, units: Units) -> float:
        """The value in E, t0, d̄/t0 or d̄ (SI units divided by the scene's unit size)."""
        if not self.has_si_unit:
            return self.number
        si = self.number * _UNITS[self.kind][self.unit]
        size = {"stress": units.stress_pa, "time": units.time_s,
                "velocity": units.velocity_m_s, "length": units.length_m}[self.kind]
        return si / size


def units_of(kind: str) -> str:
    """The accepted unit texts of `kind`, for help and error messages."""
    return ", ".join(_UNITS[kind])


def parse(text: str, kind: str, field: str) -> Quantity:
    """Reads `text` as a `kind` quantity ("stress", "time", "velocity",
    "length"); raises ValueError naming `field`, the text and what is allowed."""
    match = _NUMBER.match(str(text))
    allowed = (f"a number in {_ND_NAME[kind]} (nondimensional) or a number with one of the "
               f"units {units_of(kind)}, e.g. " +
               {"stress": "3.2MPa", "time": "10ms", "velocity": "1mm/s", "length": "0.1mm"}[kind])
    if not match:
        raise ValueError(f"{field} = {text!r}: allowed {allowed}")
    number, unit = float(match.group(1)), match.group(2) or None
    if unit == "d̄/t0":
        unit = "d/t0"
    if unit == "d̄":
        unit = "d"
    if unit is not None and unit not in _UNITS[kind]:
        raise ValueError(f"{field} = {text!r}: unknown unit {unit!r}; allowed {allowed}")
    return Quantity(kind, number, unit, str(text))


def describe(value: float, kind: str, units: Units) -> str:
    """`value` (nondimensional) as "x E (y Pa)" for messages."""
    size = {"stress": units.stress_pa, "time": units.time_s,
            "velocity": units.velocity_m_s, "length": units.length_m}[kind]
    if kind == "stress":  # stresses of faults read best in MPa
        return f"{value:.6g} E ({value * size / 1e6:.6g} MPa)"
    return f"{value:.6g} {_ND_NAME[kind]} ({value * size:.6g} {_SI_NAME[kind]})"
