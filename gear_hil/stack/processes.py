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

"""Starting and stopping child processes: by their own pid, never by name.

:func:`start` starts one child with its log file, environment and CPU niceness, in a
session (and process group) of its own, so that a Ctrl-C at the terminal reaches only the
parent, which stops its children itself, in its order. :meth:`Child.stop` sends SIGINT (or
another signal) to the child's pid, or to the process group it leads, waits a grace period,
then SIGKILLs it and returns its exit status. :func:`terminate_as_interrupt` and
:func:`signals_blocked` keep the parent's clean-up whole when SIGTERM, SIGHUP or a second
Ctrl-C arrive. ``gear-hil run`` (gear_hil.stack.run) and ``gear-hil conformance``
(gear_hil.stack.conformance_run) start and stop every process through here.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
import os
from pathlib import Path
import signal
import subprocess
import time
from typing import Iterator, Mapping, Sequence

#: The signals that stop a parent like Ctrl-C (:func:`terminate_as_interrupt`).
STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM, signal.SIGHUP})


@dataclass
class Child:
    """One started process and its log.

    ``group``: signals go to the process group the child leads (its own session), so that
    whatever it started itself is stopped with it (e.g. a shell wrapper's children).
    """

    name: str
    popen: subprocess.Popen
    log_path: Path | None
    group: bool = False

    @property
    def pid(self) -> int:
        """The process id of the child, and of the group and session it leads."""
        return self.popen.pid

    def poll(self) -> int | None:
        """Return the exit status if the child has ended, else None."""
        return self.popen.poll()

    def wait(self, timeout_s: float | None = None) -> int | None:
        """Wait up to ``timeout_s`` (None: for ever); return the exit status, None if running.

        A negative status is the signal that ended it.
        """
        try:
            return self.popen.wait(timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def send(self, sig: int) -> None:
        """Send ``sig`` to the child's pid (or its process group); nothing if it has ended.

        Raises ProcessLookupError when the group is gone.
        """
        if self.group:
            os.killpg(self.popen.pid, sig)
        else:
            self.popen.send_signal(sig)  # by pid; nothing once it is reaped

    def kill(self) -> int:
        """SIGKILL the child by pid (or its group), wait; return the exit status."""
        if self.popen.poll() is None:
            try:
                self.send(signal.SIGKILL)
            except ProcessLookupError:
                pass
        return self.popen.wait()

    def end_input(self, timeout_s: float) -> int | None:
        """Close the child's input pipe and wait up to ``timeout_s`` for it to end.

        For a child that ends on end of input; return the exit status, None if running.
        """
        if self.popen.stdin is not None:
            self.popen.stdin.close()
        return self.wait(timeout_s)

    def stop(self, grace_s: float, sig: int = signal.SIGINT) -> int:
        """Send ``sig`` (by pid or group), wait ``grace_s``, SIGKILL if still running.

        Return the exit status. With ``group``, whatever is left of the group is SIGKILLed
        after the child ended.
        """
        if self.popen.poll() is None:
            try:
                self.send(sig)
                self.popen.wait(grace_s)
            except subprocess.TimeoutExpired:
                self.send(signal.SIGKILL)
                self.popen.wait()
            except ProcessLookupError:
                self.popen.wait()
        self._clear_group()
        return self.popen.returncode

    def _clear_group(self) -> None:
        if self.group:
            try:  # whatever the group left behind (a shell wrapper's children)
                os.killpg(self.popen.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


def stop_together(children: Sequence[Child], grace_s: float, sig: int = signal.SIGINT) -> None:
    """Stop ``children`` at once, as :meth:`Child.stop` stops one, within one ``grace_s``.

    ``sig`` goes to each first (by pid or group), then each is waited for until the shared
    deadline and SIGKILLed if still running: their shutdowns overlap instead of adding up.
    """
    for c in children:
        if c.popen.poll() is None:
            try:
                c.send(sig)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + grace_s
    for c in children:
        try:
            c.popen.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            c.kill()
        c._clear_group()


def start(name: str, argv: Sequence[str], log_path: Path | None,
          env: Mapping[str, str] | None = None, *, nice: int = 0, pipes: bool = False,
          group: bool = False) -> Child:
    """Start ``argv`` as the child ``name`` in a session of its own; return it.

    Its output (stdout and stderr) goes to ``log_path`` (None: discarded), its input is
    empty. ``pipes``: text pipes instead, line-buffered: ``child.popen.stdin`` and
    ``child.popen.stdout``; stderr is the log. ``nice``: run under ``nice -n NICE`` (0:
    as this process). ``group``: :meth:`Child.stop` signals its process group. Raises
    OSError if the program cannot be started.
    """
    cmd = [*(['nice', '-n', str(nice)] if nice else []), *argv]
    with open(log_path if log_path is not None else os.devnull, 'wb') as fh:
        if pipes:
            popen = subprocess.Popen(cmd, env=env, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=fh, text=True,
                                     bufsize=1, start_new_session=True)
        else:
            popen = subprocess.Popen(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)
    return Child(name, popen, log_path, group)


def terminate_as_interrupt() -> dict:
    """Make SIGTERM and SIGHUP stop a run like Ctrl-C; return the handlers replaced.

    An ignored SIGINT is handled again too (a script that starts the command in the
    background, or nohup under a non-interactive shell, hands it over ignored): the run
    stops on SIGINT as documented, and the children it starts from here get SIGINT's
    default action (exec resets a handled signal, but keeps an ignored one ignored), so
    that stopping them by SIGINT works.
    """
    def interrupt(signum, frame):
        raise KeyboardInterrupt
    previous = {}
    wanted = {signal.SIGTERM: interrupt, signal.SIGHUP: interrupt}
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        wanted[signal.SIGINT] = signal.default_int_handler
    for sig, handler in wanted.items():
        try:
            previous[sig] = signal.signal(sig, handler)
        except ValueError:  # not the main thread: leave the handlers alone
            pass
    return previous


def restore_handlers(previous: dict) -> None:
    """Put back the signal handlers :func:`terminate_as_interrupt` replaced."""
    for sig, handler in previous.items():
        signal.signal(sig, handler)


@contextmanager
def signals_blocked(signals=STOP_SIGNALS) -> Iterator[None]:
    """Block ``signals`` in this thread meanwhile: no Ctrl-C may cut a clean-up short.

    A signal that arrives meanwhile is delivered when they are unblocked.
    """
    signal.pthread_sigmask(signal.SIG_BLOCK, signals)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, signals)
