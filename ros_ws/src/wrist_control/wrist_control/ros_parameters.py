"""Moved to wrist_parameters.ros (the parameter machinery every node shares); re-exported for the callers
that still import it from here (wrist_bringup.demo)."""

from wrist_parameters.ros import declare, package_defaults

__all__ = ["declare", "package_defaults"]
