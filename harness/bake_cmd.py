"""`lutao bake`: lutgen from the command line."""

from __future__ import annotations

from pathlib import Path

import lutgen
from lutgen.io import suffix_for
from lutgen.kernels import shader_kernel

from . import REPO_ROOT
from .errors import LutaoError, writing


def bake(output: str | None, encoding: str, fmt: str, seed: int, samples: int, noise_size: int) -> Path:
    if encoding not in lutgen.ENCODINGS:
        raise LutaoError(f"unknown encoding {encoding!r}; valid encodings: {', '.join(lutgen.ENCODINGS)}")
    if fmt not in lutgen.FORMATS:
        raise LutaoError(f"unknown format {fmt!r}; valid formats: {', '.join(lutgen.FORMATS)}")
    if samples < 1 or noise_size < 1:
        raise LutaoError("--samples and --noise-size must be >= 1")
    path = Path(output) if output else REPO_ROOT / "out" / f"lut_{encoding}_{fmt}{suffix_for(fmt)}"
    meta = {"encoding": encoding, "kernel": "paper" if samples == 16 else f"lutgen.kernel({samples}, seed=0)",
            "noise_seed": seed, "noise_size": noise_size, "samples": samples}
    try:
        lut = lutgen.bake_lut(lutgen.noise_texture(noise_size, seed), shader_kernel(samples), encoding)
        with writing(path):
            return lutgen.write(path, lut, fmt, meta)
    except lutgen.LutgenError as e:
        raise LutaoError(str(e)) from None
