"""Exceptions raised by basalseis."""

__all__ = ["SimulationError", "ResumeError"]


class SimulationError(RuntimeError):
    """A simulation became unphysical or numerically unstable and was stopped.

    Raised instead of letting NaNs or runaway particles reach memory or disk.

    Parameters
    ----------
    message : str
        What went wrong.
    step : int or None
        The time-step index (counted from the start of the simulation) at which
        the problem was detected.
    particle : int or None
        Index of the offending particle (as passed to ``add_particles``).
    """

    def __init__(self, message, step=None, particle=None):
        super().__init__(message)
        self.step = step
        self.particle = particle


class ResumeError(OSError):
    """A run's files cannot be resumed as they are: one is missing, truncated or unreadable.

    The message names the files and what to delete or rerun.  A subclass of
    ``OSError``, so code that treats damaged files as "start again" (the
    sweep's workers) handles it the same way.
    """
