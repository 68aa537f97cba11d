"""Tests of ``gear-hil demo`` (gear_hil.cli.demo): passive and active beside the paper."""


def test_demo(cli):
    code, out, _ = cli('demo', '--duration', '2', '--settle', '1')
    assert code == 0
    assert 'passive' in out and 'reduction' in out and '0.8551' in out
    code, out, _ = cli('demo', '--duration', '2', '--settle', '1', '--seeds', '3')
    assert code == 0 and 'seeds 0..2 (mean +/- sd)' in out and '+/-' in out
