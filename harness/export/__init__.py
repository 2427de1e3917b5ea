"""`lutao export --engine E`: self-contained bundles an engine can use the first time.

One small generator per engine over bundle.py's shared base (sokol-shdc's shape): each picks the
targets its engine runs, ships the programs with their manifest contract, the LUT and noise as files,
its own glue code and a README of at most 30 lines."""

from __future__ import annotations

from pathlib import Path

from ..errors import LutaoError
from . import babylonjs, bundle, threejs, unity, webgl, webgpu

ENGINES = {"webgl": webgl, "webgpu": webgpu, "threejs": threejs, "babylonjs": babylonjs, "unity": unity}


def default_variant() -> str:
    """The variant a bundle gets unless the user names one: the measured choice (choices.json)."""
    import json
    return str(json.loads(bundle.CHOICES.read_text())["default"])


def export(engine: str, variant: str, out: Path, lut_encoding: str | None = None, force: bool = False) -> list[Path]:
    if engine not in ENGINES:
        raise LutaoError(f"unknown engine {engine!r}; valid engines: {', '.join(ENGINES)}")
    shader, v = bundle.check_program(variant)
    var = bundle.catalog()[shader].variants[v]
    enc = lutgen_encoding(var.lut_encodings, lut_encoding, variant)
    b = bundle.Bundle(engine, variant, enc)
    ENGINES[engine].build(b, var)
    return bundle.write(b, out, force)


def lutgen_encoding(encodings: tuple[str, ...] | list[str], wanted: str | None, variant: str) -> str | None:
    if not encodings:
        if wanted:
            raise LutaoError(f"{variant} reads no LUT; drop --lut-encoding")
        return None
    if wanted is None:
        return encodings[0]
    if wanted not in encodings:
        raise LutaoError(f"{variant} decodes {', '.join(encodings)}, not {wanted!r} (hlsl_src/variants.toml)")
    return wanted
