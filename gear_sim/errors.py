"""Exceptions of the airframe plant core, derived from the builtins."""

from gear_hil.base.errors import GearHilError, ParameterError

__all__ = ['GearSimError', 'ParameterError', 'UnstableError']


class GearSimError(GearHilError):
    """Base class of gear_sim errors."""


class UnstableError(GearSimError, ArithmeticError):
    """The plant state became non-finite (a diverging closed loop)."""
