"""The exceptions lutgen raises; both are ValueErrors, so callers may catch either name."""


class LutgenError(ValueError):
    """Bad input to lutgen (a shape, a range, a format, a file); the message names what and where."""


class MissingExtra(LutgenError, ImportError):
    """An optional dependency is not installed; the message says which extra provides it."""
