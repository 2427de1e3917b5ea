"""`lutgen bake` (also `python -m lutgen bake`): a LUT file from the command line, for build
scripts that do not use Python. `lutao bake` takes exactly these options."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .bake import ENCODINGS, bake_lut
from .errors import LutgenError
from .io import suffix_for, write
from .kernels import noise_texture, shader_kernel
from .storage import FORMATS

# A LUT wider than a GPU's texture limit cannot be sampled: 16384 is the largest 2D size common
# GPUs take (GLES2 promises only 2048, WebGL 2 4096). Checked before any work is done.
MAX_WIDTH = 16384


def add_bake_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", help="file (default: lut_<encoding>_<format>.<ext> in the current folder)")
    p.add_argument("--encoding", default="paper", help=", ".join(ENCODINGS) + " (default: paper)")
    p.add_argument("--format", default="rgba8", help=", ".join(FORMATS) + " (default: rgba8)")
    p.add_argument("--seed", type=_whole(0), default=0, help="noise seed (>= 0)")
    p.add_argument("--samples", type=_whole(1), default=16, help="kernel size (16: the paper's kernel)")
    p.add_argument("--noise-size", type=_whole(1), default=16, help="noise texture side, texels")


def _whole(least: int):
    """An argparse type: a whole number >= least, refused by argparse (exit 2, no traceback) otherwise."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if v < least:
            raise argparse.ArgumentTypeError(f"must be >= {least}, got {v}")
        return v
    return parse


def default_name(encoding: str, fmt: str) -> str:
    return f"lut_{encoding}_{fmt}{suffix_for(fmt)}"


def bake(output: str | Path, encoding: str, fmt: str, seed: int, samples: int, noise_size: int) -> Path:
    """Bake a LUT for a SAMPLES=`samples` shader over a `noise_size` noise of `seed`, and write it."""
    if encoding not in ENCODINGS:
        raise LutgenError(f"unknown encoding {encoding!r}; valid encodings: {', '.join(ENCODINGS)}")
    if fmt not in FORMATS:
        raise LutgenError(f"unknown format {fmt!r}; valid formats: {', '.join(FORMATS)}")
    if samples < 1 or noise_size < 1:
        raise LutgenError("--samples and --noise-size must be >= 1")
    if samples * noise_size > MAX_WIDTH:
        raise LutgenError(f"{samples} samples x {noise_size} texels is a {samples * noise_size}-texel-wide LUT; "
                          f"GPUs sample at most {MAX_WIDTH}: use fewer samples or a smaller noise")
    meta = {"encoding": encoding, "kernel": "paper" if samples == 16 else f"lutgen.kernel({samples}, seed=0)",
            "noise_seed": seed, "noise_size": noise_size, "samples": samples}
    lut = bake_lut(noise_texture(noise_size, seed), shader_kernel(samples), encoding)
    return write(output, lut, fmt, meta)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="lutgen", description="The reflection LUT of 'Ambient Occlusion Rendering "
                                "Technique in the Mobile Platform utilizing Lookup Table', baked to an image file.")
    sub = p.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("bake", help="bake the LUT to a PNG/TIFF/EXR file")
    add_bake_arguments(b)
    a = p.parse_args(argv)
    try:
        path = bake(a.output or default_name(a.encoding, a.format), a.encoding, a.format, a.seed, a.samples,
                    a.noise_size)
    except LutgenError as e:
        print(f"lutgen {a.cmd}: {e}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0
