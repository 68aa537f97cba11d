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

"""The ``gear-hil`` command line: the parser of :data:`VERBS`, and the dispatch to a verb.

Bad input exits with code 2 and one line on stderr that names the problem; so does a verb
that needs ROS 2 (rclpy and the message packages, ``pip install 'gear_hil[ros]'``) where
they are not installed (gear_hil.cli.api.is_missing_ros).
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from gear_control.errors import LawError
from gear_hil import __version__
from gear_hil.base.errors import CommandLineError, GearHilError, ParameterError
from gear_hil.cli import (analyze, bench, conformance, demo, paper, param, recover, replay,
                          report, run, simulate, tune)
from gear_hil.cli.api import EXIT_BAD_INPUT, flag_message, is_missing_ros
from runway_gen.errors import RunwayError

#: The verbs of ``gear-hil``, in the order of ``gear-hil --help``: the one registration.
#: Each module has ``HELP``, ``add_arguments(parser)`` and ``main(args) -> int``.
VERBS = {'simulate': simulate, 'run': run, 'demo': demo, 'bench': bench, 'report': report,
         'paper': paper, 'tune': tune, 'analyze': analyze, 'recover': recover,
         'conformance': conformance, 'replay': replay, 'param': param}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # noqa: D102 - argparse hook
        raise CommandLineError(message)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``gear-hil``."""
    parser = _Parser(prog='gear-hil', description='Active landing-gear HIL tools.')
    parser.add_argument('--version', action='version', version=f'gear-hil {__version__}')
    sub = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    for name, verb in VERBS.items():
        verb.add_arguments(sub.add_parser(name, help=verb.HELP))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``gear-hil``; returns the exit code."""
    command = None
    try:
        args = build_parser().parse_args(argv)
        command = args.command
        return VERBS[command].main(args)
    except ModuleNotFoundError as exc:
        if not is_missing_ros(exc):
            raise
        print(f'gear-hil: error: {command} needs ROS 2 (rclpy and the message packages), '
              f'and {exc.name} is not installed: pip install "gear_hil[ros]", or source a '
              'ROS 2 Jazzy install', file=sys.stderr)
    except CommandLineError as exc:
        print(f'gear-hil: error: {exc}', file=sys.stderr)
    except ParameterError as exc:
        print(f'gear-hil: error: {flag_message(exc)}', file=sys.stderr)
    except (GearHilError, LawError, RunwayError) as exc:
        print(f'gear-hil: error: {exc}', file=sys.stderr)
    except KeyboardInterrupt:
        print('gear-hil: interrupted', file=sys.stderr)
        return 130
    return EXIT_BAD_INPUT


if __name__ == '__main__':
    sys.exit(main())
