"""What every gear_hil node shell shares: the main() pattern and diagnostics."""

from __future__ import annotations

import sys
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from gear_hil.errors import GearHilError, ParameterError


def run_node(factory: Callable[[], Node], args=None) -> int:
    """Init, build the node, spin (until ``node.done`` if it has one), clean up.

    A bad parameter logs one line and returns 2; Ctrl-C and SIGTERM end the spin quietly.
    Returns the node's ``exit_code`` (0 unless it set one).
    """
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        done = getattr(node, 'done', None)
        if done is not None:
            executor.spin_until_future_complete(done)
        else:
            executor.spin()
        code = getattr(node, 'exit_code', 0)
    except ParameterError as exc:
        print(f'[{getattr(factory, "NODE_NAME", "node")}] invalid parameter {exc}',
              file=sys.stderr)
        code = 2
    except GearHilError as exc:
        print(f'[{getattr(factory, "NODE_NAME", "node")}] {exc}', file=sys.stderr)
        code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code
