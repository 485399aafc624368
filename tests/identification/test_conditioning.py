import numpy as np
import pytest
from t3kr.identification import (
    IdentificationError,
    IllConditionedError,
    check_conditioning,
    condition_number,
    conditioning,
)

from t3kr.errors import T3KRError

NAMES = ("a", "b", "c")


def test_equilibrated_condition_number_does_not_depend_on_units():
    rng = np.random.default_rng(0)
    matrix = rng.normal(size=(50, 3))
    units = np.array([1e-3, 1.0, 1e4])
    np.testing.assert_allclose(condition_number(matrix * units), condition_number(matrix), rtol=1e-10)


def test_relative_condition_number_uses_the_nominal_parameters():
    rng = np.random.default_rng(0)
    matrix = rng.normal(size=(50, 3))
    scale = np.array([1.0, 1.0, 1e-4])  # the third parameter's torque is 1e4 times smaller
    assert condition_number(matrix, scale) > 1e3 > condition_number(matrix)


def test_zero_and_round_off_columns_make_the_matrix_rank_deficient():
    rng = np.random.default_rng(1)
    matrix = rng.normal(size=(40, 3))
    for idle in (0.0, 1e-15):
        matrix[:, 1] = idle * rng.normal(size=40)
        result = conditioning(matrix)
        assert result.rank == 2 and result.condition == np.inf
        with pytest.raises(IllConditionedError, match=r"rank deficient \(rank 2 < 3 parameters\).*b") as info:
            check_conditioning(matrix, NAMES)
        assert isinstance(info.value, T3KRError)
        np.testing.assert_allclose(np.abs(info.value.weak_direction), [0.0, 1.0, 0.0], atol=1e-8)


def test_nearly_collinear_columns_are_ill_conditioned_and_named():
    rng = np.random.default_rng(2)
    matrix = rng.normal(size=(40, 3))
    matrix[:, 2] = matrix[:, 0] + 1e-5 * rng.normal(size=40)
    with pytest.raises(IllConditionedError, match=r"ill-conditioned .* > 1e\+03") as info:
        check_conditioning(matrix, NAMES, max_condition=1e3)
    weak = dict(zip(NAMES, np.abs(info.value.weak_direction), strict=True))
    assert weak["a"] > 0.5 and weak["c"] > 0.5 and weak["b"] < 0.1


def test_bad_shapes_are_identification_errors():
    with pytest.raises(IdentificationError, match="rows >= n"):
        conditioning(np.ones((2, 3)))
    with pytest.raises(IdentificationError, match="not finite"):
        conditioning(np.full((5, 2), np.nan))
