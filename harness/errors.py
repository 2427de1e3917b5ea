"""Domain errors: the only exceptions the CLI turns into a message and an exit code.

Each is raised at an input or output boundary with a message that names the file and what to do;
anything else that escapes is a bug and keeps its traceback.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


class LutaoError(Exception):
    """A user-facing failure: bad input, a missing tool, a shader that does not compile.

    `str(err)` is the whole message the user sees; it names the file and what to do.
    """

    exit_code = 2


class ToolMissing(LutaoError):
    exit_code = 3


class RendererUnavailable(ToolMissing):
    """No renderer of a kind on this machine (no EGL display, no Vulkan adapter, no Chromium): the
    one condition under which a test that needs it may skip."""


class CompileError(LutaoError):
    exit_code = 4


class OutputError(LutaoError):
    """A file or folder could not be written (full disk, read-only folder, permissions)."""


@contextmanager
def writing(path: Path | str) -> Iterator[None]:
    """Turn an OSError while writing `path` into an OutputError that names it."""
    try:
        yield
    except OSError as e:
        where = e.filename or path
        raise OutputError(f"{where}: cannot write it ({e.strerror or e}); check free space and permissions") from None
