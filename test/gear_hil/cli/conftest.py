"""Fixtures of the command-line tests: ``gear-hil`` run in this process."""

import pytest

from gear_hil.cli.main import main


@pytest.fixture
def cli(capsys):
    """Return a function running ``gear-hil ARGV...`` here: (exit code, stdout, stderr)."""
    def run(*argv):
        code = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return code, out, err
    return run


@pytest.fixture
def one_line_error(cli):
    """Return a check: ``gear-hil ARGV`` exits 2, prints nothing, one error line with NEEDLE."""
    def check(argv, needle):
        code, out, err = cli(*argv)
        assert code == 2 and out == ''
        assert err.startswith('gear-hil: error: ') and err.count('\n') == 1, err
        assert needle in err, err
        assert 'Traceback' not in err
    return check
