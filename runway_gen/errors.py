"""Exceptions of the runway generator, derived from the builtins.

Every message is one line that names the problem (and, for files, the file and the
row or column), so a command-line tool can print it as-is.
"""


class RunwayError(Exception):
    """Base class of every runway_gen error."""


class ProfileError(RunwayError, ValueError):
    """A deterministic runway profile is malformed, unreadable or too short."""
