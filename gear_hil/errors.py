"""Exceptions shared across gear_hil, derived from the builtins."""


class GearHilError(Exception):
    """Base class of every gear_hil error."""


class ParameterError(GearHilError, ValueError):
    """A parameter is missing, of the wrong type, non-finite or out of range.

    Parameters
    ----------
    field : str
        Dotted name of the offending field, e.g. ``airframe.nose.strut_stiffness_n_per_m``.
    message : str
        What is wrong with it.

    """

    def __init__(self, field: str, message: str):
        self.field = field
        super().__init__(f'{field}: {message}' if field else message)


class ParamsFileError(GearHilError, OSError):
    """A parameter file cannot be read or parsed."""
