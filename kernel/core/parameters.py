"""Validated parametric parts: field declarations with units, and the checks.

Every parametric part of the kernel is a frozen dataclass whose fields are
declared with :func:`parameter`, so the command line, the OpenSCAD twins and
the docs read names, units and defaults from one place. Validation raises
:class:`ParameterError` (a ``ValueError``) that names the parameter, its value
and the rule it broke (house style rule 7).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any

import numpy as np

UNIT_LENGTH = "mm"
UNIT_ANGLE = "deg"


class ParameterError(ValueError):
    """A parameter value that breaks a rule of its part.

    Attributes
    ----------
    name : str
        The parameter's field name, e.g. ``"clearance"``.
    value : object
        The rejected value.
    rule : str
        The rule, in words, e.g. ``"must be > 0"``.
    """

    def __init__(self, name: str, value: Any, rule: str):
        self.name = name
        self.value = value
        self.rule = rule
        super().__init__(f"{name} = {_shown(value)}: {rule}")


def _shown(value: Any) -> str:
    """``repr(value)``, shortened for huge integers (``10**400`` has 401 digits)."""
    text = repr(value)
    if isinstance(value, numbers.Integral) and len(text) > 24:
        return f"{text[:6]}...({len(str(abs(int(value))))} digits)"
    return text


class ParameterTypeError(ParameterError, TypeError):
    """A parameter of the wrong type (a string where a number belongs)."""


def parameter(
    default: float | int | None,
    unit: str,
    symbol: str,
    description: str,
) -> Any:
    """Declare a dataclass field of a parametric part.

    Parameters
    ----------
    default : float, int or None
        Default value; ``None`` means "derived from other parameters", and
        the part's ``__post_init__`` replaces it.
    unit : str
        ``"mm"``, ``"deg"`` or ``""`` for counts.
    symbol : str
        The symbol of the seed's table, e.g. ``"r"`` or ``"theta_1"``.
    description : str
        One line for ``--help`` and the OpenSCAD Customizer.
    """
    return dataclasses.field(
        default=default,
        metadata={"unit": unit, "symbol": symbol, "description": description},
    )


def check_number(name: str, value: Any) -> float:
    """Return ``value`` as a float, or raise if it is not a finite number.

    Any real number counts (``int``, ``float``, NumPy scalars: ``numbers.Real``).

    Raises
    ------
    ParameterTypeError
        ``value`` is not a real number (``bool``, ``numpy.bool_`` and strings included).
    ParameterError
        ``value`` is NaN, infinite, or an integer too large for a float (``10**400``).
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ParameterTypeError(name, value, f"must be a number, not {type(value).__name__}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise ParameterError(name, value, "must be a finite number")
    return number


def check_positive(name: str, value: Any) -> float:
    """Return ``value`` as a float, or raise unless it is a finite number > 0."""
    number = check_number(name, value)
    if number <= 0:
        raise ParameterError(name, value, "must be > 0")
    return number


def unit_vector(vector: Any, name: str):
    """``vector`` (3,) as a float64 unit vector, or ``ValueError`` naming it unless
    it is finite and non-zero."""
    value = np.asarray(vector, dtype=np.float64).reshape(3)
    length = float(np.linalg.norm(value))
    if not np.isfinite(length) or length == 0.0:
        raise ValueError(f"{name} = {value.tolist()}: must be a finite non-zero vector")
    return value / length


def require(condition: bool, name: str, value: Any, rule: str) -> None:
    """Raise :class:`ParameterError` for ``name = value`` unless ``condition``."""
    if not condition:
        raise ParameterError(name, value, rule)


def field_info(part_type: type) -> list[tuple[str, Any, dict[str, str]]]:
    """List ``(name, default, metadata)`` for each declared field of a part."""
    return [(f.name, f.default, dict(f.metadata)) for f in dataclasses.fields(part_type)]
