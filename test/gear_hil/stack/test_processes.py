# Copyright 2026 gear_hil maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Starting and stopping child processes by their pid: logs, exit status, grace, no leftover."""

import os
import select
import signal
import sys
import threading

from gear_hil.stack import processes
from gear_hil.stack.processes import (restore_handlers, signals_blocked, STOP_SIGNALS,
                                      terminate_as_interrupt)
import pytest

PY = sys.executable
#: Says it is ready (its SIGINT handler in place) on stdout, then waits for a signal. (In
#: short sleeps, not signal.pause(): a signal that comes between the print and the pause
#: would leave the pause waiting for another, and the test waiting for the SIGKILL.)
POLITE = ('import signal, sys, time\n'
          'def bye(*a):\n'
          '    print("bye", file=sys.stderr, flush=True)\n'
          '    raise SystemExit(0)\n'
          'signal.signal(signal.SIGINT, bye)\n'
          'print("ready", flush=True)\n'
          'while True:\n'
          '    time.sleep(0.05)\n')
#: The same, but deaf to SIGINT: only SIGKILL ends it.
DEAF = ('import signal\n'
        'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
        'print("ready", flush=True)\n'
        'while True:\n'
        '    signal.pause()\n')


def _ready(child) -> str:
    """Wait for the child's first line on its stdout pipe (it is set up), return the rest."""
    assert child.popen.stdout.readline() == 'ready\n'
    return child.popen.stdout.read() if child.poll() is not None else ''


def _gone(pid: int, timeout_s: float = 60.0) -> bool:
    """Wait for the process ``pid`` (any, not only a child) to end; whether it did."""
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:
        return True
    try:
        return bool(select.select([fd], [], [], timeout_s)[0])
    finally:
        os.close(fd)


def test_a_child_logs_to_its_file_and_its_exit_status_is_returned(tmp_path):
    log = tmp_path / 'c.log'
    child = processes.start('c', [PY, '-c', 'import sys; print("out"); '
                                  'print("err", file=sys.stderr); raise SystemExit(3)'], log)
    assert child.wait() == 3 and child.poll() == 3
    assert sorted(log.read_text().split()) == ['err', 'out'] and child.log_path == log
    assert child.stop(10.0) == 3                  # ended already: nothing sent


def test_the_environment_is_the_one_given(tmp_path):
    child = processes.start('env', [PY, '-c', 'import os; print(os.environ["GEAR_X"])'],
                            tmp_path / 'env.log', {**os.environ, 'GEAR_X': 'seven'})
    assert child.wait() == 0 and (tmp_path / 'env.log').read_text() == 'seven\n'


def test_a_child_has_a_session_of_its_own_and_the_niceness_asked(tmp_path):
    child = processes.start('n', [PY, '-c', 'import os; print(os.getsid(0), os.getpgid(0), '
                                  'os.nice(0))'], tmp_path / 'n.log', nice=5)
    assert child.wait() == 0
    sid, pgid, nice = map(int, (tmp_path / 'n.log').read_text().split())
    assert sid == pgid == child.pid
    assert nice == min(os.nice(0) + 5, 19)


def test_without_a_log_the_output_is_discarded():
    child = processes.start('quiet', [PY, '-c', 'print("nobody reads this")'], None)
    assert child.wait() == 0 and child.log_path is None


def test_stop_sends_sigint_by_pid_and_the_child_ends_cleanly(tmp_path):
    child = processes.start('polite', [PY, '-c', POLITE], tmp_path / 'p.log', pipes=True)
    _ready(child)
    assert child.stop(60.0) == 0
    assert (tmp_path / 'p.log').read_text() == 'bye\n'  # its handler ran: it was asked
    assert _gone(child.pid)


def test_a_child_deaf_to_sigint_is_killed_after_the_grace(tmp_path):
    child = processes.start('deaf', [PY, '-c', DEAF], tmp_path / 'd.log', pipes=True)
    _ready(child)
    assert child.stop(0.2) == -signal.SIGKILL
    assert child.poll() == -signal.SIGKILL and _gone(child.pid)


# On SIGINT: leave a mark, then end only once the other child left its own.
WAITS_FOR = ('import os, signal, sys, time\n'
             'mine, theirs = sys.argv[1:]\n'
             'def bye(*a):\n'
             '    open(mine, "w").close()\n'
             '    while not os.path.exists(theirs):\n'
             '        time.sleep(0.01)\n'
             '    raise SystemExit(0)\n'
             'signal.signal(signal.SIGINT, bye)\n'
             'print("ready", flush=True)\n'
             'while True:\n'
             '    time.sleep(0.05)\n')


def test_children_stopped_together_are_all_asked_before_any_is_waited_for(tmp_path):
    a, b = tmp_path / 'a', tmp_path / 'b'
    pair = [processes.start(n, [PY, '-c', WAITS_FOR, str(m), str(t)], None, pipes=True)
            for n, m, t in (('a', a, b), ('b', b, a))]
    ended = processes.start('ended', [PY, '-c', 'pass'], None)
    for child in pair:
        _ready(child)
    ended.wait()
    # One by one, a would wait for b's mark until the grace ran out and be killed.
    processes.stop_together([*pair, ended], 60.0)
    assert [c.poll() for c in pair] == [0, 0] and ended.poll() == 0
    deaf = [processes.start(f'deaf{i}', [PY, '-c', DEAF], None, pipes=True) for i in (1, 2)]
    for child in deaf:
        _ready(child)
    processes.stop_together(deaf, 0.2)  # deaf to SIGINT: killed at the shared deadline
    assert [c.poll() for c in deaf] == [-signal.SIGKILL] * 2
    assert all(_gone(c.pid) for c in (*pair, *deaf))


def test_stop_with_sigterm_and_kill(tmp_path):
    child = processes.start('t', [PY, '-c', DEAF], tmp_path / 't.log', pipes=True)
    _ready(child)
    assert child.stop(60.0, signal.SIGTERM) == -signal.SIGTERM
    child = processes.start('k', [PY, '-c', DEAF], tmp_path / 'k.log', pipes=True)
    _ready(child)
    assert child.kill() == -signal.SIGKILL and child.kill() == -signal.SIGKILL


def test_a_child_that_ends_on_end_of_input(tmp_path):
    child = processes.start('cat', [PY, '-c', 'import sys; n = len(sys.stdin.read()); '
                                    'print(n, file=sys.stderr)'], tmp_path / 'cat.log',
                            pipes=True)
    child.popen.stdin.write('four')
    assert child.end_input(60.0) == 0 and (tmp_path / 'cat.log').read_text() == '4\n'
    deaf = processes.start('deaf', [PY, '-c', DEAF], tmp_path / 'd.log', pipes=True)
    _ready(deaf)
    assert deaf.end_input(0.1) is None and deaf.poll() is None  # still running: not ended
    assert deaf.stop(0.1) == -signal.SIGKILL


#: Starts a grandchild deaf to SIGINT in its own process group and prints its pid.
WRAPPER = ('import subprocess, sys, time\n'
           f'g = subprocess.Popen([sys.executable, "-c", {DEAF!r}], stdout=subprocess.PIPE,'
           ' text=True)\n'
           'assert g.stdout.readline() == "ready\\n"\n'
           'print("ready", g.pid, flush=True)\n'
           'while True:\n'
           '    time.sleep(0.05)\n')  # no signal.pause(): see POLITE


def test_a_group_is_stopped_with_what_its_leader_started(tmp_path):
    child = processes.start('wrapper', [PY, '-c', WRAPPER], tmp_path / 'w.log', pipes=True,
                            group=True)
    word, grandchild = child.popen.stdout.readline().split()
    assert word == 'ready'
    assert os.getpgid(int(grandchild)) == child.pid
    assert child.stop(60.0) == -signal.SIGINT     # the leader has no handler
    assert _gone(int(grandchild))                 # SIGKILLed with the group


def test_a_program_that_cannot_start_raises(tmp_path):
    with pytest.raises(OSError):
        processes.start('none', [str(tmp_path / 'no-such-program')], tmp_path / 'none.log')


def test_sigterm_and_sighup_become_ctrl_c_until_restored():
    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    previous = terminate_as_interrupt()
    try:
        assert set(previous) == {signal.SIGTERM, signal.SIGHUP}
        with pytest.raises(KeyboardInterrupt):
            signal.pthread_kill(threading.get_ident(), signal.SIGTERM)
            signal.pthread_sigmask(signal.SIG_BLOCK, [])  # a call: the handler runs by now
    finally:
        restore_handlers(previous)
    assert {s: signal.getsignal(s) for s in before} == before


def _ignores_sigint(pid: int) -> bool:
    """Whether process ``pid`` ignores SIGINT (its SigIgn mask in /proc)."""
    line = next(x for x in open(f'/proc/{pid}/status') if x.startswith('SigIgn:'))
    return bool(int(line.split()[1], 16) & (1 << (signal.SIGINT - 1)))


def test_an_ignored_sigint_is_handled_during_a_run_and_its_children_get_the_default(tmp_path):
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a background job gets it
    try:
        ignored = processes.start('ignored', [PY, '-c', DEAF.replace(
            'signal.signal(signal.SIGINT, signal.SIG_IGN)', 'pass')], None, pipes=True)
        previous = terminate_as_interrupt()
        try:
            assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
            polite = processes.start('polite', [PY, '-c', POLITE.replace(
                'signal.signal(signal.SIGINT, bye)', 'pass')], tmp_path / 'p.log', pipes=True)
            _ready(polite)
            _ready(ignored)
            assert _ignores_sigint(ignored.pid) and not _ignores_sigint(polite.pid)
            assert polite.stop(60.0) == -signal.SIGINT    # the default action: it ends
            assert ignored.stop(0.5) == -signal.SIGKILL   # inherited the ignore
        finally:
            restore_handlers(previous)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)


def test_signals_blocked_holds_a_signal_until_the_end():
    got = []
    previous = signal.signal(signal.SIGUSR1, lambda signum, frame: got.append(signum))
    try:
        with signals_blocked({signal.SIGUSR1}):
            signal.pthread_kill(threading.get_ident(), signal.SIGUSR1)
            assert signal.SIGUSR1 in signal.sigpending() and got == []
        signal.pthread_sigmask(signal.SIG_BLOCK, [])  # a call: the handler runs by now
        assert got == [signal.SIGUSR1]
    finally:
        signal.signal(signal.SIGUSR1, previous)
    assert signal.SIGINT in STOP_SIGNALS and signal.SIGHUP in STOP_SIGNALS
