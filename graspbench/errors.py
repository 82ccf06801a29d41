"""Errors raised by graspbench.

Every error is a :class:`GraspbenchError`; its message is one line that names what was
wrong and, where there is a finite set of valid values, lists them.
"""

from __future__ import annotations

from collections.abc import Iterable


class GraspbenchError(Exception):
    """Base class of every error raised on purpose by graspbench."""


class UnknownNameError(GraspbenchError, KeyError):
    """A name (object, robot, planner, task variant, ...) that does not exist."""

    def __init__(self, kind: str, name: object, valid: Iterable[str]) -> None:
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        super().__init__(f"unknown {kind} {name!r}; valid {kind}s are: {', '.join(self.valid)}")

    def __str__(self) -> str:  # KeyError would add quotes around the message.
        return str(self.args[0])


class ConfigError(GraspbenchError, ValueError):
    """A configuration value (or file) that is malformed or out of range."""


class InvalidPoseError(GraspbenchError, ValueError):
    """A pose that is non-finite, non-rigid or otherwise unusable."""


class AssetError(GraspbenchError):
    """A robot/scene/object asset that is missing or malformed."""
