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

"""What every gear_hil node shell shares: the main() pattern and diagnostics."""

from __future__ import annotations

import os
import re
import signal
import struct
import sys
import threading
import time
from typing import Callable

from gear_hil.base.cpus import format_cpu_list, parse_cpu_list
from gear_hil.base.errors import GearHilError, ParameterError, ParamsFileError, single_line
from gear_hil.base.params import check_domain_id, load_yaml
from gear_hil.contract.ros_params import undeclared_overrides
from gear_hil.contract.topics import ROSOUT_ARG
from gear_hil.stack.processes import restore_handlers
import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

#: What a node started without ROS_AUTOMATIC_DISCOVERY_RANGE uses (docs/security.md).
DEFAULT_DISCOVERY_RANGE = 'LOCALHOST'


def lean(kwargs: dict) -> dict:
    """Node options without what a HIL node does not need on its hot path.

    No parameter services (every parameter is read-only and recorded in the MCAP metadata),
    no /rosout publisher (logs still go to the console) unless the node is started with
    ROS 2's ``--ros-args --enable-rosout-logs`` (:func:`rosout_requested`; ``gear-hil run
    --rosout`` does so), and no type-description service: each of these adds entities the
    executor walks on every wake-up. Explicit ``kwargs`` win.
    """
    from rclpy.parameter import Parameter

    out = {'start_parameter_services': False,
           'enable_rosout': rosout_requested(kwargs.get('cli_args')), **kwargs}
    overrides = list(out.get('parameter_overrides') or [])
    if not any(p.name == 'start_type_description_service' for p in overrides):
        overrides.append(Parameter('start_type_description_service', value=False))
    out['parameter_overrides'] = overrides
    return out


def rosout_requested(cli_args=None) -> bool:
    """Return whether the process (or ``cli_args``) has ``--enable-rosout-logs`` as a ROS arg.

    rcl's own flag: rcl logs to /rosout by default, so only the explicit flag, after
    ``--ros-args``, turns on a gear_hil node's /rosout publisher.
    """
    for args in (sys.argv, list(cli_args or ())):
        if '--ros-args' in args and ROSOUT_ARG in args[args.index('--ros-args'):]:
            return True
    return False


def _thread_ids() -> list[int]:
    """Return the ids of this process's threads ([0], this thread, without /proc)."""
    try:
        return [int(t) for t in os.listdir('/proc/self/task')]
    except OSError:
        return [0]


def realtime_priority(priority: int) -> str | None:
    """Put every thread of this process (the DDS ones too) under SCHED_FIFO ``priority``.

    A rig's control loop runs this way; so do plant_node's stepping thread and the
    pid_nodes in real-time mode. Threads created later inherit the policy from their
    creator (hence no SCHED_RESET_ON_FORK: in Linux it applies to new threads as well).
    Returns None on success, else why it was refused; then every thread is back under the
    normal scheduler.
    """
    done = []
    for tid in _thread_ids():
        try:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
            done.append(tid)
        except ProcessLookupError:
            continue  # the thread ended meanwhile
        except (OSError, AttributeError) as exc:
            for back in done:  # all or nothing: no thread left half-switched
                try:
                    os.sched_setscheduler(back, os.SCHED_OTHER, os.sched_param(0))
                except OSError:
                    pass
            return str(exc)
    return None


def thread_priority(priority: int) -> str | None:
    """Put the calling thread (only) under SCHED_FIFO ``priority``; None, or why refused."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))  # 0: this thread
    except (OSError, AttributeError) as exc:
        return str(exc)
    return None


def fifo_or_warn(priority: int, logger) -> bool:
    """Put every thread under SCHED_FIFO ``priority``; if refused, log one warning.

    Returns whether it was granted. The real-time plant and pid_nodes start this way.
    """
    if refused := realtime_priority(priority):
        logger.warning(f'no real-time scheduling ({refused}); expect jitter')
        return False
    return True


def stepping_priority(priority: int, logger) -> Callable[[], None] | None:
    """Real-time scheduling of a process with a stepping thread (plant_node).

    Every thread goes under SCHED_FIFO ``priority`` (:func:`fifo_or_warn`; 0 keeps
    normal scheduling), and the returned function, run first in the stepping thread,
    raises that thread one priority higher: a step that falls due then preempts the
    callbacks and DDS threads of the whole stack, which run at ``priority``
    (docs/performance.md). Returns None when there is nothing to raise. Logs the outcome.
    """
    if not priority or not fifo_or_warn(priority, logger):
        return None
    if priority >= 99:  # SCHED_FIFO's highest: nothing above it
        logger.warning('every thread at SCHED_FIFO priority 99: the stepping thread cannot '
                       'be raised above the rest (use 98 or less)')
        return None
    above = priority + 1
    logger.info(f'every thread at SCHED_FIFO priority {priority}, the stepping thread at '
                f'{above}')

    def raise_stepping() -> None:
        if refused := thread_priority(above):
            logger.warning(f'stepping thread left at {priority} ({refused})')
    return raise_stepping


def pin_to_cpus(cpus: frozenset[int]) -> None:
    """Restrict every thread of this process (the DDS ones too) to ``cpus``.

    Threads created later inherit the mask from their creator. Raises ParameterError
    (``cpu_affinity``) when a CPU is not available to this process, before changing any.
    """
    allowed = os.sched_getaffinity(0)
    missing = cpus - allowed
    if missing:
        raise ParameterError('cpu_affinity', f'CPU {format_cpu_list(missing)} is not available '
                             f'to this process (it may use {format_cpu_list(allowed)})')
    done: set[int] = set()
    while todo := [t for t in _thread_ids() if t not in done]:  # until no thread is new
        for tid in todo:
            done.add(tid)
            try:
                os.sched_setaffinity(tid, cpus)
            except ProcessLookupError:
                continue  # the thread ended meanwhile
            except OSError as exc:  # e.g. a cpuset that refuses these CPUs
                raise ParameterError('cpu_affinity', f'CPU {format_cpu_list(cpus)} refused: '
                                     f'{exc.strerror}') from None


#: The kernel's PM QoS interface: a request holds while its file stays open.
CPU_DMA_LATENCY = '/dev/cpu_dma_latency'


def hold_cpu_dma_latency(latency_us: int,
                         path: str | None = None) -> tuple[int | None, str | None]:
    """Ask that idle CPUs wake within ``latency_us`` while the returned file stays open.

    With 0 the idle CPUs poll instead of halting, as cyclictest asks; on a virtual machine
    that saves the wake-up of a halted virtual CPU on every message. The request ends when
    the file is closed, also when the process dies. Returns ``(fd, None)``, or
    ``(None, why)`` when the system refuses (e.g. no permission). ``path`` defaults to
    :data:`CPU_DMA_LATENCY`.
    """
    path = CPU_DMA_LATENCY if path is None else path
    try:
        fd = os.open(path, os.O_WRONLY)
    except OSError as exc:
        return None, f'{path}: {exc.strerror}'
    try:
        os.write(fd, struct.pack('i', latency_us))
    except OSError as exc:
        os.close(fd)
        return None, f'{path}: {exc.strerror}'
    return fd, None


def place(node: Node) -> int | None:
    """Apply the node's ``cpu_affinity`` and ``cpu_dma_latency_us`` (when its cfg has them).

    Returns the PM QoS file to keep open while the node runs, or None. A CPU that is not
    available raises ParameterError; a refused PM QoS request is a warning.
    """
    cfg = getattr(node, 'cfg', None)
    cpus = parse_cpu_list(getattr(cfg, 'cpu_affinity', ''))
    if cpus:
        pin_to_cpus(cpus)
        node.get_logger().info(f'every thread on CPU {format_cpu_list(cpus)}')
    latency_us = getattr(cfg, 'cpu_dma_latency_us', -1)
    if latency_us < 0:
        return None
    fd, refused = hold_cpu_dma_latency(latency_us)
    if refused:
        node.get_logger().warning(f'cpu_dma_latency_us not applied ({refused}); idle CPUs '
                                  'may wake slowly')
    else:
        node.get_logger().info(f'idle CPUs held to a {latency_us} us wake-up latency')
    return fd


def wait_for_acks(node: Node, publishers, timeout_s: float) -> bool:
    """Wait until every reader acknowledged what ``publishers`` sent, within ``timeout_s``.

    For a node that exits on its own: its last messages may still be in flight when its
    writers are destroyed. One deadline covers all publishers; a miss, or a context shut
    down meanwhile, is logged as a warning and returns False.
    """
    end = time.monotonic() + timeout_s
    for pub in publishers:
        left = end - time.monotonic()
        if left <= 0.0 or not node.context.ok() or not pub.wait_for_all_acked(
                Duration(nanoseconds=int(left * 1e9))):
            node.get_logger().warning(f'{pub.topic_name}: the last messages were not '
                                      f'acknowledged by every reader within {timeout_s:g} s')
            return False
    return True


def default_to_localhost(environ=os.environ) -> bool:
    """Set ROS_AUTOMATIC_DISCOVERY_RANGE to LOCALHOST if unset (or empty); tell whether it was.

    DDS then stays on this machine unless the user widens it (SUBNET, plus ROS_STATIC_PEERS
    for hosts multicast does not reach). rcl reads the variable in ``rclpy.init``.
    """
    if environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'):
        return False
    environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = DEFAULT_DISCOVERY_RANGE
    return True


def ros_params_files(args) -> list[str]:
    """Return the ``--params-file`` paths among the ROS arguments of ``args`` (or sys.argv)."""
    argv = list(sys.argv if args is None else args)
    files, in_ros, i = [], False, 0
    while i < len(argv):
        arg = argv[i]
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg == '--params-file' and i + 1 < len(argv):
            files.append(argv[i + 1])
            i += 1
        i += 1
    return files


def check_startup(args) -> None:
    """Check what rcl would refuse with a traceback: ROS_DOMAIN_ID and the params files.

    Raises
    ------
    ParameterError
        ROS_DOMAIN_ID is not an integer in 0..232.
    ParamsFileError
        A ``--params-file`` is unreadable, not YAML or not a mapping (the message names the
        file and the line).

    """
    domain = os.environ.get('ROS_DOMAIN_ID', '').strip()
    if domain:
        try:
            value = int(domain)
        except ValueError:
            raise ParameterError('ROS_DOMAIN_ID', f'must be an integer, got {domain!r}') from None
        check_domain_id(value)
    for path in ros_params_files(args):
        load_yaml(path)


def rcl_message(exc: Exception) -> str:
    """Return rcl's error as one line, without its source locations."""
    return re.sub(r', at [^ ,]+:\d+', '', single_line(exc))


def _quietly(call: Callable[[], object]) -> None:
    """Call ``call`` during teardown, where a second signal or a context gone down is normal."""
    try:
        call()
    except (KeyboardInterrupt, ExternalShutdownException, _rclpy.RCLError):
        pass


#: What ends a node's spin, as Ctrl-C does.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _stop_on_signals(stop: threading.Event) -> dict:
    """Make SIGINT and SIGTERM set ``stop``; return the handlers replaced ({} off the main thread).

    rclpy's own handlers end in a KeyboardInterrupt, which Python raises in whatever code
    runs next: when that is code the C++ EventsExecutor called (registering a QoS event
    handler in its first spin), the exception cannot pass through C++ and the process
    aborts ("terminate called after throwing ... KeyboardInterrupt"; measured: 4 to 6 of
    60 Ctrl-Cs sent as a node started). A flag raises nothing anywhere.
    """
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.signal(sig, lambda signum, frame: stop.set()) for sig in STOP_SIGNALS}


def run_node(factory: Callable[[], Node], args=None) -> int:
    """Init, build the node, spin (until ``node.done`` if it has one), clean up.

    Without ROS_AUTOMATIC_DISCOVERY_RANGE the node discovers on localhost only (one info
    line says so). A bad parameter, an unknown one, an unreadable params file, a bad
    ROS_DOMAIN_ID or ROS argument logs one line and returns 2; Ctrl-C and SIGTERM end the
    spin quietly. The node's ``cpu_affinity`` and ``cpu_dma_latency_us`` are applied once it
    is built (:func:`place`). Returns the node's ``exit_code`` (0 unless it set one).
    """
    stop = threading.Event()
    previous = _stop_on_signals(stop)  # from the start: a Ctrl-C never raises in here
    try:
        return _run_node(factory, args, stop, previous)
    finally:
        restore_handlers(previous)


def _run_node(factory: Callable[[], Node], args, stop: threading.Event, previous: dict) -> int:
    """:func:`run_node`, once SIGINT and SIGTERM set ``stop``."""
    name = getattr(factory, 'NODE_NAME', 'node')
    localhost = default_to_localhost()
    try:
        check_startup(args)
        # Signals are this function's: see _stop_on_signals (rclpy's would raise).
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except _rclpy.UnknownROSArgsError as exc:
        unknown = ' '.join(re.findall(r"'([^']*)'", str(exc))) or str(exc)
        print(f'[{name}] cannot start: unknown ROS argument(s) {unknown}', file=sys.stderr)
        return 2
    except (ParameterError, ParamsFileError, _rclpy.RCLError) as exc:
        print(f'[{name}] cannot start: {rcl_message(exc)}', file=sys.stderr)
        return 2
    if localhost:
        get_logger(name).info(
            'ROS_AUTOMATIC_DISCOVERY_RANGE was unset: discovery stays on LOCALHOST; set it to '
            'SUBNET (and ROS_STATIC_PEERS if needed) to reach other machines')
    node = None
    executor = None
    latency_fd = None
    code = 0
    try:
        node = factory()
        unknown = undeclared_overrides(node)  # for a node that skips declare_params
        if unknown:
            raise ParameterError(unknown[0], 'unknown parameter (this node does not declare '
                                 'it; check the name and the params-file section)')
        latency_fd = place(node)
        # rclpy's C++ EventsExecutor: far less Python per wake-up than the
        # SingleThreadedExecutor. It is woken for signals only between timed spins.
        executor = EventsExecutor(context=node.context)
        executor.add_node(node)
        done = getattr(node, 'done', None) or Future()
        while node.context.ok() and not done.done() and not stop.is_set():
            executor.spin_until_future_complete(done, timeout_sec=0.2)  # a signal: <= 0.2 s
        # Stopped by a signal before it was done: 0, as a KeyboardInterrupt would give.
        code = 0 if stop.is_set() and not done.done() else getattr(node, 'exit_code', 0)
    except ParameterError as exc:
        print(f'[{name}] invalid parameter {exc}', file=sys.stderr)
        code = 2
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        # a parameter declared by hand, not through declare_params: rclpy's own check
        text, _, param = rcl_message(exc).rpartition(': ')  # rclpy puts the name last
        print(f'[{name}] invalid parameter {param}: {text}', file=sys.stderr)
        code = 2
    except GearHilError as exc:
        print(f'[{name}] {exc}', file=sys.stderr)
        code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except _rclpy.RCLError as exc:
        if node is not None:
            raise
        # rcl refused the node itself, e.g. SROS2 asked of a Fast DDS without security
        print(f'[{name}] cannot start: {rcl_message(exc)}', file=sys.stderr)
        code = 2
    finally:
        restore_handlers(previous)  # a second Ctrl-C interrupts the teardown
        if executor is not None:
            # The executor unregisters its callbacks while the node's entities still exist
            # (its destructor would do it too, but only after destroy_node). The aborts
            # once blamed on this order came from KeyboardInterrupts: see _stop_on_signals.
            _quietly(executor.shutdown)
        if latency_fd is not None:
            os.close(latency_fd)  # the PM QoS request ends with the node
        if node is not None:
            close = getattr(node, 'close', None)
            if close is not None:
                _quietly(close)
            node.destroy_node()
        try:
            rclpy.try_shutdown()
        except _rclpy.RCLError:
            pass  # a signal handler shut the context down at the same moment
    return code
