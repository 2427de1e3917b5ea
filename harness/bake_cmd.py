"""`lutao bake`: lutgen's own bake command, with lutao's default output folder."""

from __future__ import annotations

from pathlib import Path

from lutgen import LutgenError
from lutgen import cli as lutgen_cli

from . import REPO_ROOT
from .errors import LutaoError, writing


def bake(output: str | None, encoding: str, fmt: str, seed: int, samples: int, noise_size: int) -> Path:
    try:
        path = Path(output) if output else REPO_ROOT / "out" / lutgen_cli.default_name(encoding, fmt)
        with writing(path):
            return lutgen_cli.bake(path, encoding, fmt, seed, samples, noise_size)
    except LutgenError as e:
        raise LutaoError(str(e)) from None
