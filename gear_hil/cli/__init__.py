"""The ``gear-hil`` command (no rclpy at import).

:mod:`~gear_hil.cli.main` builds the parser from its registry of verb modules, one per verb
(each with ``add_arguments(parser)`` and ``main(args)``); :mod:`~gear_hil.cli.api` holds what
the verbs share.
"""
