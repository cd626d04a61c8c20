"""Errors a user can cause, each mapped to a CLI exit code (2 bad input, 3 diverged)."""

from __future__ import annotations


class NeurotrackError(Exception):
    """Base class: a message meant for the user, one line."""

    exit_code = 1


class ConfigError(NeurotrackError, ValueError):
    """A scenario, override or argument that cannot be used; the message names the key."""

    exit_code = 2


class DivergedError(NeurotrackError):
    """A simulation left the finite / bounded region."""

    exit_code = 3
