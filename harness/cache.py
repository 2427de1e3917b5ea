"""Where lutao keeps what it can recompute: ground truth, noise floors, oracle answers, builds.

One root for every kind, `lutao/data` in the user's cache folder (XDG_CACHE_HOME, else ~/.cache) unless
`LUTAO_DATA_CACHE` names another folder (the
tests give each session its own, so no test sees what a developer's run or another session left).
Every entry is keyed by what it was computed from and written atomically, so a cache can only make
a run faster, never change what it finds.
"""

from __future__ import annotations

import os
from pathlib import Path

from . import assets

ENV = "LUTAO_DATA_CACHE"


def root() -> Path:
    return Path(os.environ[ENV]).resolve() if os.environ.get(ENV) else assets.user_cache() / "data"


def folder(kind: str) -> Path:
    """The cache folder of one kind of entry (`ground_truth`, `noise_floor`, `oracle`, `build`)."""
    return root() / kind


def key(*parts: object) -> str:
    """A short digest of JSON-able parts and arrays: what an entry was computed from."""
    import hashlib
    import json

    import numpy as np
    h = hashlib.sha256()
    for p in parts:
        if isinstance(p, np.ndarray):
            h.update(f"{p.dtype}{p.shape}".encode())
            h.update(np.ascontiguousarray(p).tobytes())
        else:
            h.update(json.dumps(p, sort_keys=True, default=str).encode())
        h.update(b"\0")
    return h.hexdigest()[:16]


def arrays(kind: str, name: str, compute, use: bool = True) -> dict:
    """The arrays stored under `kind`/`name`.npz, computed by `compute()` (a dict of arrays) when
    absent. Processes that need the same entry take turns (a lock beside it): the second loads what
    the first wrote instead of computing it again. A cache that cannot be written costs time only."""
    import fcntl

    import numpy as np

    from .files import atomic_path
    if not use:
        return compute()
    path = folder(kind) / f"{name}.npz"

    def load() -> dict | None:
        try:
            with np.load(path) as z:
                return {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError):   # absent, or torn by a writer that died: recompute
            return None
    got = load()
    if got is not None:
        return got
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        lock = path.with_suffix(".lock").open("a")
    except OSError as e:
        _unwritable(e)
        return compute()
    with lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        got = load()
        if got is not None:
            return got
        value = compute()
        try:
            with atomic_path(path) as tmp:
                np.savez_compressed(tmp, **value)
        except Exception as e:
            _unwritable(e)
        return value


_warned: set[str] = set()


def _unwritable(e: Exception) -> None:
    """A cache that cannot be written costs time only, but says so, once per process: a
    LUTAO_DATA_CACHE naming a file or a read-only folder is a setting to fix, not to ignore."""
    where = str(root())
    if where in _warned:
        return
    _warned.add(where)
    import sys
    why = getattr(e, "strerror", None) or str(e)
    named = f"{ENV}={os.environ[ENV]}" if os.environ.get(ENV) else f"the cache folder {where}"
    print(f"lutao: warning: {named} cannot be written ({why}); caching is off, so this run recomputes what it "
          f"could reuse: point {ENV} at a writable folder", file=sys.stderr)
