"""Parameter checks name the parameter, the value and the rule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kernel.core.parameters import ParameterError, ParameterTypeError, check_number, check_positive, require


@pytest.mark.parametrize("value", ["5", None, True, [1.0]])
def test_non_numbers_raise_a_type_error_that_is_also_a_value_error(value):
    with pytest.raises(ParameterTypeError) as caught:
        check_number("radius", value)
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, TypeError)
    assert caught.value.name == "radius"
    assert "must be a number" in str(caught.value)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_numbers_are_refused(value):
    with pytest.raises(ParameterError, match="finite"):
        check_number("length", value)


@pytest.mark.parametrize("value", [0, -0.1, -5])
def test_non_positive_values_are_refused(value):
    with pytest.raises(ParameterError, match=r"clearance = .*: must be > 0"):
        check_positive("clearance", value)


def test_integers_are_accepted_as_floats():
    assert check_positive("radius", 3) == 3.0 and isinstance(check_positive("radius", 3), float)


def test_require_reports_the_rule():
    with pytest.raises(ParameterError) as caught:
        require(False, "width", 2.0, "must exceed the slot")
    assert (caught.value.name, caught.value.value, caught.value.rule) == ("width", 2.0, "must exceed the slot")


@pytest.mark.parametrize("value", [np.int64(5), np.int32(5), np.float32(5.0), np.float64(5.0), np.uint8(5)])
def test_numpy_scalars_are_numbers(value):
    assert check_positive("radius", value) == 5.0


@pytest.mark.parametrize("value", [np.bool_(True), np.array([5.0]), complex(5, 0)])
def test_numpy_booleans_arrays_and_complex_are_not(value):
    with pytest.raises(ParameterTypeError):
        check_number("radius", value)


@pytest.mark.parametrize("value", [10**400, -(10**400)])
def test_integers_beyond_any_float_are_refused_by_rule_not_overflow(value):
    with pytest.raises(ParameterError, match="finite") as caught:
        check_number("radius", value)
    assert "401 digits" in str(caught.value) and len(str(caught.value)) < 80
