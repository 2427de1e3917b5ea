"""The npm packages the browser paths need (three, babylonjs, n8ao, ...): installed on first use
from the lock lutao ships (harness/export/package-lock.json) into the user's cache, never from a
checkout's node_modules. One folder per lock digest, so two lutao versions never share one, and
`npm ci --prefer-offline` re-installs from npm's own cache without the network once it has run."""

from __future__ import annotations

import fcntl
import hashlib
import shutil
import subprocess
from pathlib import Path

from . import assets
from .errors import ToolMissing
from .files import atomic_write

LOCK_DIR = assets.HARNESS / "export"
FILES = ("package.json", "package-lock.json")
INSTALL = "apt-get install nodejs npm"
# npm ci of three + babylonjs + n8ao takes ~20 s from npm's cache; minutes from the registry.
TIMEOUT_S = 900


def _digest() -> str:
    h = hashlib.sha256()
    for f in FILES:
        h.update((LOCK_DIR / f).read_bytes())
    return h.hexdigest()[:16]


def folder() -> Path:
    """Where this lutao's npm packages are (or will be) installed."""
    return assets.user_cache() / "npm" / _digest()


def node_modules(install: bool = True) -> Path:
    """The node_modules folder of the shipped lock, `npm ci` into the user's cache when absent."""
    where = folder()
    done = where / ".lutao-installed"
    if done.is_file() or not install:
        return where / "node_modules"
    npm = shutil.which("npm")
    if npm is None:
        raise ToolMissing(f"npm not found: the browser paths need the npm packages of {LOCK_DIR / FILES[1]}. "
                          f"Install it with `{INSTALL}`")
    where.mkdir(parents=True, exist_ok=True)
    with (where / ".lock").open("a") as lock:
        # Two processes on first use: the second waits and finds the first one's install.
        fcntl.flock(lock, fcntl.LOCK_EX)
        if done.is_file():
            return where / "node_modules"
        for f in FILES:
            shutil.copyfile(LOCK_DIR / f, where / f)
        try:
            res = subprocess.run([npm, "ci", "--no-audit", "--no-fund", "--ignore-scripts", "--prefer-offline",
                                  "--silent"], cwd=where, capture_output=True, text=True, timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired:
            raise ToolMissing(f"npm ci in {where} did not finish in {TIMEOUT_S} s; is the npm registry reachable?") from None
        if res.returncode != 0:
            tail = (res.stderr or res.stdout).strip().splitlines()[-3:]
            raise ToolMissing(f"npm ci in {where} failed ({'; '.join(tail)}); the browser paths need the packages "
                              f"its lock pins. Check that the npm registry is reachable, then run lutao again")
        atomic_write(done, _digest())
    return where / "node_modules"
