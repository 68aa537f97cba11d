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

"""``gear-hil simulate``: one offline simulation; its RMS table, or JSON, or a recording."""

from __future__ import annotations

import argparse
import json
import sys

from gear_control.laws import law_summary
from gear_hil.analysis.rows import get as _get, ROWS
from gear_hil.base.errors import CommandLineError
from gear_hil.base.progress import progress_bar
from gear_hil.cli.api import (add_controller_options, add_run_options, add_runway_source,
                              config_from_args, is_missing_ros, law_from_args, new_output,
                              runway_source, stability, summary)
from gear_hil.sim.simulate import simulate

HELP = 'offline simulation, prints the RMS table'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``gear-hil simulate`` to ``parser``."""
    add_run_options(parser)
    parser.add_argument('--mode', default='active', choices=['passive', 'active'])
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--out', metavar='FILE.mcap|DIR',
                        help='also write the run as the DDS recorder would: an .mcap file, or '
                        'any other path a rosbag2 bag folder (never overwrites)')
    add_runway_source(parser)
    add_controller_options(parser)


def main(args: argparse.Namespace) -> int:
    """Run one offline simulation and print its RMS table."""
    config, law = law_from_args(args, config_from_args(args, args.mode))
    loop = stability(config, law)  # before the run: a law that fails here costs nothing
    out = new_output(args.out, 'simulate') if args.out else None
    if out is not None:  # the recording's messages are ROS 2's: said before the run
        try:
            from gear_hil.nodes.export import write_offline_mcap
        except ModuleNotFoundError as exc:
            if not is_missing_ros(exc):
                raise
            raise CommandLineError(f'--out: a recording needs ROS 2 (rclpy and the message '
                                   f'packages), and {exc.name} is not installed: pip install '
                                   '"gear_hil[ros]", or source a ROS 2 Jazzy install') from None
    runway, source = runway_source(args, config)
    with progress_bar(f'simulate {config.mode}', args.quiet) as bar:
        result = simulate(config, keep=out is not None, progress=bar, runway=runway, law=law)
    if out is not None:
        imu = law is not None and law.spec.needs_imu(law.params, config.dt_s)
        write_offline_mcap(out, config, result, {**config.to_dict(), **law_summary(law)}, imu,
                           law)
        print(f'wrote {out}', file=sys.stderr)
    if args.json:
        doc = summary(config, result, law)
        doc['config']['runway_source'] = source
        doc['stability'] = loop
        print(json.dumps(doc, indent=2))
        return 0
    rms = result.rms()
    rp = config.runway
    mode = config.mode if law is None else f'{config.mode} ({law.name})'
    print(f'grade {rp.grade}, {rp.speed_m_per_s:g} m/s, {mode}, seed {rp.seed}: RMS over '
          f'{config.settle_s:g}-{config.duration_s:g} s, dt {config.dt_s * 1e3:g} ms')
    for key, label, unit in ROWS:
        print(f'  {label:<28} {_get(rms, key):12.6g} {unit}')
    if config.mode == 'active':
        print(loop.get('summary') or loop['reason'])
    return 0
