"""pid_node: one gear's PID controller over DDS (a thin shell over DiscretePid).

One process per gear, chosen by the parameter ``gear:=nose|left_main|right_main``. Each
strut sample s(t_k) is answered by one valve command l_k stamped with the sample's stamp.
"""

from __future__ import annotations


from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from gear_control.params import GEARS, ControllerParams
from gear_control.pid import DiscretePid
from gear_hil import interfaces as itf
from gear_hil.errors import ParameterError
from gear_hil.node_util import lean, realtime_priority, run_node
from gear_hil.node_params import PidNodeParams
from gear_hil.ros_params import declare_params


class PidNode(Node):
    """Subscribes /gear/<gear>/strut, publishes /gear/<gear>/valve_cmd."""

    NODE_NAME = 'pid_node'

    def __init__(self, **kwargs):
        super().__init__(self.NODE_NAME, **lean(kwargs))
        gear = self.declare_parameter('gear', 'nose', ParameterDescriptor(
            description=f'which gear this controller drives (one of: {", ".join(GEARS)})',
            read_only=True)).value
        if gear not in GEARS:
            raise ParameterError('gear', f'must be one of {", ".join(GEARS)}, got {gear!r}')
        self.gear = gear
        defaults = PidNodeParams(pid=getattr(ControllerParams(), gear))
        self.cfg = declare_params(self, PidNodeParams, defaults=defaults)
        self.pid = DiscretePid(self.cfg.pid, self.cfg.dt_s)
        self.last_k = -1
        self._msg = None  # one message, refilled per answer
        self.duplicates = 0
        self.answered = 0
        self.pub_valve = itf.publisher_factory(self, self.cfg.realtime)(itf.valve_topic(gear))
        self.pub_diag = itf.publisher_factory(self, self.cfg.realtime)(itf.DIAGNOSTICS)
        itf.subscription_factory(self, self.cfg.realtime)(itf.strut_topic(gear), self._on_strut)
        self.every = max(1, int(round(1.0 / self.cfg.dt_s)))
        if self.cfg.realtime and self.cfg.realtime_priority:  # as a rig's controller would
            refused = realtime_priority(self.cfg.realtime_priority)
            if refused:
                self.get_logger().warning(f'no real-time scheduling ({refused}); expect jitter')

    def _on_strut(self, msg) -> None:
        t_ns = itf.from_stamp(msg.header.stamp)
        k = itf.step_of(t_ns, self.cfg.dt_s)
        if k <= self.last_k:
            self.duplicates += 1
            return
        self.last_k = k
        s, _, _ = itf.strut_values(self.gear, msg)
        spool = 0.0 if self.cfg.passive else self.pid.update(s)
        self._msg = itf.valve_msg(self.gear, t_ns, spool, out=self._msg)
        self.pub_valve.publish(self._msg)
        self.answered += 1
        if self.answered % self.every == 0:
            self.pub_diag.publish(itf.diagnostics_msg(
                t_ns, f'pid_node/{self.gear}', itf.OK, 'running',
                {'answered': self.answered, 'duplicates': self.duplicates,
                 'saturated': self.pid.saturated}))


def main(args=None):
    """Entry point of pid_node."""
    raise SystemExit(run_node(PidNode, args))


if __name__ == '__main__':
    main()
