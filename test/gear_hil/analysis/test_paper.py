"""Tests of gear_hil.analysis.paper (the study; ``gear-hil paper`` is in test/gear_hil/cli)."""

import numpy as np
import pytest

from gear_hil.analysis.paper import ModeStats


def test_mode_stats_check_shapes():
    with pytest.raises(ValueError):
        ModeStats({}, {'nose': np.zeros(2), 'left_main': np.zeros(3)})
