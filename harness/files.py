"""Every output file lutao writes goes through here: to a temporary beside it, fsync'd, then renamed
into place. A full disk or a kill costs the new file, never the old one, and leaves no temporary.

`atomic_write` takes the bytes or text; `atomic_path` hands a temporary path to a library that
writes files itself (OpenImageIO, NumPy, matplotlib) and renames it once the library is done.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from .errors import writing


def _tmp_for(path: Path) -> Path:
    # The suffix stays last: libraries choose the file format by it (.png, .npz, .svg).
    return path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")


@contextmanager
def atomic_path(path: Path | str) -> Iterator[Path]:
    """A temporary path beside `path`; renamed onto `path` when the block ends without an error,
    removed when it raises. OSErrors become an OutputError naming `path`."""
    path = Path(path)
    tmp = _tmp_for(path)
    with writing(path):
        path.parent.mkdir(parents=True, exist_ok=True)
    try:
        yield tmp
        with writing(path):
            if not tmp.exists():
                raise FileNotFoundError(2, "the writer produced no file", str(tmp))
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
            tmp.replace(path)
    finally:
        with suppress(OSError):
            tmp.unlink()


PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"


def check_png_complete(tmp: Path, path: Path) -> None:
    """A PNG a library wrote to `tmp` ends with its IEND chunk, else the write was cut short:
    OpenImageIO's PNG writer reports success on a full disk (ENOSPC at its buffered write, measured
    on /dev/full), and the truncated file must not be renamed onto `path`."""
    from .errors import OutputError
    size = 0
    try:
        with open(tmp, "rb") as fh:
            fh.seek(0, os.SEEK_END)
            size = fh.tell()
            fh.seek(max(0, size - len(PNG_END)))
            ok = fh.read(len(PNG_END)) == PNG_END
    except OSError:
        ok = False
    if not ok:
        raise OutputError(f"{path}: cannot write it (the image came out incomplete: {size} bytes)"
                          "; check free space and permissions")


def atomic_write(path: Path | str, data: str | bytes) -> Path:
    """Write `data` (text as UTF-8) to `path` atomically."""
    path = Path(path)
    with atomic_path(path) as tmp, writing(path):
        with open(tmp, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
            fh.flush()
            os.fsync(fh.fileno())
    return path


def read_json(path: Path | str, fix: str) -> object:
    """A JSON file lutao wrote earlier; a missing, unreadable or corrupt one is a LutaoError that
    names it and says what to do (`fix`, e.g. "run `lutao build` again")."""
    import json

    from .errors import LutaoError
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except OSError as e:
        raise LutaoError(f"{path}: cannot read it ({e.strerror or e}); {fix}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise LutaoError(f"{path}: not valid JSON ({e}); {fix}") from None


def link_problem(path: Path | str) -> str | None:
    """"a symbolic link loop" or "a symbolic link to nothing" when `path` is such a link, else None:
    what "no such file" or "File exists" would otherwise say of it."""
    import errno
    path = Path(path)
    if not path.is_symlink() or path.exists():
        return None
    try:
        os.stat(path)
    except OSError as e:
        return "a symbolic link loop" if e.errno == errno.ELOOP else "a symbolic link to nothing"
    return None


def folder_problem(path: Path | str, flag: str, fix: str = "give a folder") -> str | None:
    """Why `flag path` cannot be the folder it must be (a file, a link loop, a link to nothing), else
    None; a missing path is no problem here (an output folder is created, an input one is named by
    whoever reads it)."""
    path = Path(path)
    link = link_problem(path)
    if link:
        return f"{flag} {path} is {link}; remove the link or {fix}"
    if path.exists() and not path.is_dir():
        return f"{flag} {path} is a file, not a folder; {fix}"
    return None


def ready_out(path: Path | str, flag: str = "--out") -> Path:
    """An output folder checked before any work starts (a command that runs for minutes must not find
    at its end that it cannot write): created if missing, refused by name when it is a file, a
    symbolic link loop or a link to nothing, or not writable (a probe file is made and removed)."""
    import errno
    import tempfile

    from .errors import OutputError
    path = Path(path)
    if path.is_symlink() and not path.exists():
        try:
            os.stat(path)
        except OSError as e:
            what = "a symbolic link loop" if e.errno == errno.ELOOP else "a symbolic link to nothing"
            raise OutputError(f"{flag} {path} is {what}; remove the link or give another folder") from None
    if path.exists() and not path.is_dir():
        raise OutputError(f"{flag} {path} is a file, not a folder; give a folder")
    with writing(path):
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".lutao-probe-", dir=path)
        os.close(fd)
        os.unlink(probe)
    return path
