"""The one exception lutgen raises for bad input; a ValueError, so callers may catch either."""


class LutgenError(ValueError):
    """Bad input to lutgen (a shape, a range, a format, a file); the message names what and where."""
