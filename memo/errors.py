"""The one error type `memo` raises for bad input; the CLI prints it and exits non-zero."""


class RunError(Exception):
    """A problem with what the user asked for (paths, runs, checkpoints, robots, tasks)."""
