"""Errors raised for bad input: one line naming the file, the field and the problem."""


class InputError(ValueError):
    """Bad user input; ``str(err)`` is a single line fit to show without a traceback."""


class ScenarioError(InputError):
    """A scenario file (or a scenario built in code) is malformed or impossible."""
