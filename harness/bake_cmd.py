"""`lutao bake`: lutgen's own bake command; without -o the file goes to the current folder, as its help says."""

from __future__ import annotations

from pathlib import Path

from lutgen import LutgenError
from lutgen import cli as lutgen_cli

from .errors import LutaoError, writing


def bake(output: str | None, encoding: str, fmt: str, seed: int, samples: int, noise_size: int) -> Path:
    try:
        path = Path(output) if output else Path.cwd() / lutgen_cli.default_name(encoding, fmt)
        with writing(path):
            return lutgen_cli.bake(path, encoding, fmt, seed, samples, noise_size)
    except LutgenError as e:
        raise LutaoError(str(e)) from None
