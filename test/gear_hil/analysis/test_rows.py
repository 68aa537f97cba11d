"""Tests of gear_hil.analysis.rows: the shared RMS table rows and the dotted-key lookup."""

import pytest

from gear_hil.analysis import signals as analysis

from gear_hil.cli import simulate as cli
from gear_hil.analysis.rows import ROWS, get


def test_rows_name_analysis_responses_with_their_units():
    assert len(ROWS) == 9 and len({k for k, _, _ in ROWS}) == 9
    for key, label, unit in ROWS:
        assert key in analysis.RESPONSES, key
        assert analysis.SIGNALS[analysis.RESPONSES[key]][3] == unit, key
        assert label
    assert [k for k, _, _ in ROWS] == [k for k in analysis.RESPONSES
                                       if not k.startswith('active_force.')]


def test_get_follows_dotted_keys():
    table = {'bounce_accel': 1.5, 'strut_travel': {'nose': 2.5}}
    assert get(table, 'bounce_accel') == 1.5
    assert get(table, 'strut_travel.nose') == 2.5
    with pytest.raises(KeyError):
        get(table, 'strut_travel.left_main')


def test_cli_uses_the_shared_rows():
    assert cli.ROWS is ROWS and cli._get is get
