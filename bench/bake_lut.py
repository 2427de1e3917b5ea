"""Bake speed: lutgen.bake_lut against a direct per-texel transliteration of paper figure 4.

Floor (issue 3): a 64-sample LUT over 64x64 noise in <= 50 ms. Run: .venv/bin/python bench/bake_lut.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _clock import measure

import lutgen


def figure4_loops(noise: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """Paper figure 4, loop for loop (Unity C# to Python), for the speed comparison only."""
    h, w, _ = noise.shape
    n = len(kernel)
    out = np.zeros((h, w * n, 4), dtype=np.float32)
    for i_sam in range(n):
        for x in range(w):
            for y in range(h):
                r = noise[y, x]
                s = kernel[i_sam]
                d = s[0] * r[0] + s[1] * r[1] + s[2] * r[2]
                ray = (s[0] - 2.0 * r[0] * d, s[1] - 2.0 * r[1] * d, s[2] - 2.0 * r[2] * d)
                code = 4 * (ray[0] < 0) + 2 * (ray[1] < 0) + (ray[2] < 0)
                out[y, i_sam * w + x] = (abs(ray[0]), abs(ray[1]), abs(ray[2]), code / 256.0)
    return out


def main() -> None:
    noise = lutgen.noise_texture(64, 0)
    kern = lutgen.kernel(64, 0)
    fast = measure(lambda: lutgen.bake_lut(noise, kern, "paper"), runs=9)
    slow = measure(lambda: figure4_loops(noise, kern), runs=3, warmup=0)
    same = np.allclose(figure4_loops(noise, kern), lutgen.bake_lut(noise, kern, "paper"), atol=1e-6)
    res = {"case": "64 samples x 64x64 noise", "vectorized": fast, "figure4_loops": slow,
           "speedup_wall": slow["wall_median_s"] / fast["wall_median_s"], "outputs_equal": bool(same),
           "floor_ms": 50.0, "meets_floor": fast["wall_median_s"] * 1000 <= 50.0}
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
