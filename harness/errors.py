"""The one exception type the CLI turns into a clear message and a non-zero exit."""


class LutaoError(Exception):
    """A user-facing failure: bad input, a missing tool, a shader that does not compile.

    `str(err)` is the whole message the user sees; it names the file and what to do.
    """

    exit_code = 2


class ToolMissing(LutaoError):
    exit_code = 3


class CompileError(LutaoError):
    exit_code = 4
