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

"""``gear-hil recover BROKEN.mcap OUT.mcap``: :func:`gear_hil.bag.recover.recover` of one file."""

from __future__ import annotations

import argparse

from gear_hil.bag.recover import recover
from gear_hil.base.errors import RecordingError, RecordingFormatError
from gear_hil.base.progress import progress_bar

HELP = ('write a complete MCAP from a recording whose writer was killed (no footer); never '
        'overwrites')


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``gear-hil recover`` to ``p``."""
    p.add_argument('broken', metavar='BROKEN', help='the recording cut short: an .mcap file or '
                   'a bag folder')
    p.add_argument('out', metavar='OUT.mcap', help='the file to create (must not exist)')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def main(args: argparse.Namespace) -> int:
    """Recover one recording; print what was written."""
    with progress_bar('recover', args.quiet) as bar:
        try:
            res = recover(args.broken, args.out, bar)
        except OSError as exc:
            if isinstance(exc, RecordingError):
                raise
            raise RecordingFormatError(f'{exc.filename or args.broken}: '
                                       f'{exc.strerror or exc}') from None
    state = 'was already complete' if res.source_finished else 'had no footer'
    print(f'recovered {res.messages} messages up to t = {res.last_log_time_ns / 1e9:.3f} s '
          f'into {res.out_path} ({args.broken} {state})')
    return 0
