"""Tests of runway_gen.base: the RunwayBlock result object and argument checks."""

import numpy as np
import pytest

from gear_hil.base.errors import ParameterError
from runway_gen.base import RunwayBlock, RunwaySource, check_n_steps, check_positive
from runway_gen.generator import RunwayGenerator
from runway_gen.params import RunwayParams


def test_block_times_and_read_only_arrays():
    z = np.arange(12.0).reshape(4, 3)
    block = RunwayBlock(z, z / 2, start_step=10, dt_s=0.5)
    assert block.n_steps == 4 and block.t0_s == 5.0
    np.testing.assert_allclose(block.time_s, [5.0, 5.5, 6.0, 6.5])
    with pytest.raises(ValueError):
        block.elevation_m[0, 0] = 1.0


def test_generator_is_a_runway_source():
    assert isinstance(RunwayGenerator(RunwayParams(), 0.001, 9.7), RunwaySource)


def test_checks():
    assert check_n_steps(3) == 3
    with pytest.raises((ValueError, TypeError)):
        check_n_steps(-1)
    with pytest.raises((ParameterError, ValueError)):
        check_positive('dt_s', 0.0)
