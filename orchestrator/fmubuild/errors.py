"""The FMU build layer's own error (the engine's, `BuildUnavailable` among them, are
`wavecat.orchestrator.cosim.errors`')."""

from __future__ import annotations

__all__ = ["FmusUnavailable"]


class FmusUnavailable(RuntimeError):
    """The FMUs a command needs are not there and cannot be built here; the message says how to fix it."""
