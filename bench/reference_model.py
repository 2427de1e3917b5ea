"""Reference-model speed: one 256x256 frame of the 16-sample LUT variant at float32.

Floor (issue 3): <= 2 s on the 2-core machine. Run: .venv/bin/python bench/reference_model.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _clock import measure

import lutgen
from harness import scenes
from harness.reference import LutInput, ReferenceInputs, render_lut, render_reflect


def main() -> None:
    s = scenes.load("crease")
    gb = scenes.gbuffer(s, 256, 256)
    noise = lutgen.noise_bytes(16, 0)
    inp = ReferenceInputs(gb.encoded, noise, scenes.shader_params(s, 256, 256), 256, 256)
    lut = LutInput(lutgen.quantize(lutgen.bake_lut(lutgen.noise_texture(16, 0)), "rgba8"))
    res = {"lut_float32": measure(lambda: render_lut(inp, lut, {}, "float32")),
           "lut_binary16": measure(lambda: render_lut(inp, lut, {}, "binary16")),
           "reflect_float32": measure(lambda: render_reflect(inp, {}, "float32")),
           "floor_s": 2.0}
    res["meets_floor"] = res["lut_float32"]["wall_median_s"] <= 2.0
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
