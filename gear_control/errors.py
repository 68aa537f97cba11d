"""Exceptions raised by the gear_control core, derived from the builtins."""


class ControlError(Exception):
    """Base class of every gear_control error."""


class ShapeMismatchError(ControlError, ValueError):
    """An input array does not have the controller's state shape."""


class MeasurementError(ControlError, ValueError):
    """A measurement is not finite (NaN or infinite); the controller state is unchanged."""
