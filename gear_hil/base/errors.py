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

"""Exceptions shared across gear_hil, derived from the builtins."""

import errno


def single_line(text: object) -> str:
    """Return ``str(text)`` on one line: each run of whitespace (newlines too) as one space."""
    return ' '.join(str(text).split())


class GearHilError(Exception):
    """Base class of every gear_hil error."""


class ParameterError(GearHilError, ValueError):
    """A parameter is missing, of the wrong type, non-finite or out of range.

    Parameters
    ----------
    field : str
        Dotted name of the offending field, e.g. ``airframe.nose.strut_stiffness_n_per_m``.
    message : str
        What is wrong with it; kept as :attr:`reason`.

    Attributes
    ----------
    field : str
        As given.
    reason : str
        The message without the field: what a caller that names the field its own way
        (a command-line flag, a prefixed parameter) puts after that name.

    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.reason = message
        super().__init__(f'{field}: {message}' if field else message)


class ParamsFileError(GearHilError, OSError):
    """A parameter file cannot be read or parsed."""


class RecordingError(GearHilError):
    """Base class of the errors of MCAP recording and reading (``gear_hil.bag``)."""


class RecordingExistsError(RecordingError, FileExistsError):
    """A recording would overwrite an existing file; recordings are never overwritten.

    Parameters
    ----------
    path : str
        The file that already exists.

    """

    def __init__(self, path: str):
        self.message = f'{path}: file exists; recordings are never overwritten, choose a new path'
        super().__init__(self.message)
        self.errno = errno.EEXIST
        self.filename = path

    def __str__(self) -> str:
        return self.message


class RecordingFormatError(RecordingError, ValueError):
    """A file is not MCAP, or is corrupt (bad magic, CRC mismatch, broken record)."""


class RecordingUsageError(RecordingError, ValueError):
    """A recording writer was used wrongly (unknown topic, bad time stamp, finished writer)."""


class MessageDefinitionError(RecordingError, LookupError):
    """The .msg definition of a message type (or of one of its fields) cannot be found."""


class ScenarioError(GearHilError, ValueError):
    """A fault-injection scenario YAML is unreadable, malformed or invalid.

    Parameters
    ----------
    message : str
        What is wrong.
    path : str
        The scenario file ('' when built from Python).
    index : int or None
        Index of the offending entry of ``faults`` (None: the top level).
    field : str
        The offending key ('' when the entry or file as a whole is wrong).

    """

    def __init__(self, message: str, path: str = '', index: int | None = None,
                 field: str = ''):
        self.message, self.path, self.index, self.field = message, path, index, field
        where = '' if index is None else f'faults[{index}]'
        if field:
            where = f'{where}.{field}' if where else field
        parts = [p for p in (path, where) if p]
        super().__init__(': '.join(parts + [message]))


class ReplayError(GearHilError, ValueError):
    """A replay cannot be set up: an unknown topic, a bad speed, nothing to replay."""


class CommandLineError(GearHilError, ValueError):
    """A command-line value is wrong (reported in one line, exit 2).

    Raised by the verbs of ``gear-hil`` (:mod:`gear_hil.cli`) and by the functions they call
    with a flag's value; defined here, so that it is one class also when the CLI runs as
    ``python -m gear_hil.cli.main``.
    """
