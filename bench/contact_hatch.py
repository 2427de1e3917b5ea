"""The contact cross-hatch (issue 28): hbao's per-pixel rotation read from the 16x16 random noise tile,
seen through the pipeline's 4x4 depth-aware blur, traced on the NumPy model of hbao.hlsl (float32,
320x180, contact at R = 1.5) and removed by noise data alone (a 4x4-periodic tile), no shader change.

Each variant's AO after the 4x4 blur is compared with its rotation-averaged image (the same variant
under 32 constant rotations spread over its period, averaged, then blurred): what is left is what the
noise does. Measured as the rms of that residual, its period-16 part (the residual folded by
(x mod 16, y mod 16): the cross-hatch) and its period-4 row part (folded by y mod 4: the bands a tile
leaves where the blur is one row wide), beside the headline score on every scene at R = 0.5 (no
worse a score is the bar).

Noise tiles, each the 16x16 texture the shader reads (a 4x4 tile repeated four times each way):
- random16: the paper's noise (lutgen.noise_bytes(16, 0), random RGB8), which hbao was given before;
- bayer4: the 16 rotations of the variant's period, stratified, in Bayer order;
- rows4: the 16 rotations with every row of the tile four evenly spaced ones (k, k + 4, k + 8,
  k + 12 sixteenths of the period) and every column one of each coarse quarter (a Latin square):
  a 4x4 blur averages all 16; where the floor is seen so obliquely that the depth-aware blur keeps
  only its own row, that row alone is still an even set. The one hbao is now given (lutgen.rotation_noise).
The default and d8 variants read the rotation from R (angle = R * 2 pi; period a quarter and an
eighth of a turn), hbao.fast from RG as a unit vector (two directions: half a turn).

    .venv/bin/python bench/contact_hatch.py [--out out]     # about 3 minutes on 2 cores
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import lutgen
from harness import scenes
from harness.files import atomic_write
from harness.reference.models import render_variant
from harness.stages import inputs, score
from harness.toolchain.variants import catalog

RES = (320, 180)
BLUR = 4
# Each variant's rotation period (a fraction of a turn) and which channels carry it.
PERIOD = {"default": 0.25, "d8": 0.125, "fast": 0.5}
LATIN = np.array([[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]])
ORDERS = {"bayer4": np.array([[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]]),
          "rows4": 4 * LATIN + np.arange(4)[:, None]}


def texel(variant: str, frac: np.ndarray) -> np.ndarray:
    """RGB in [0, 1] holding the rotation `frac` (a fraction of the variant's period) as it reads it."""
    turn = frac * PERIOD[variant]
    t = np.full((*frac.shape, 3), 0.5)
    if variant == "fast":
        t[..., 0], t[..., 1] = (np.cos(2 * np.pi * turn) + 1) / 2, (np.sin(2 * np.pi * turn) + 1) / 2
    else:
        t[..., 0] = turn
    return t


def tile(variant: str, order: np.ndarray) -> np.ndarray:
    return np.round(np.tile(texel(variant, (order + 0.5) / 16.0), (4, 4, 1)) * 255).astype(np.uint8)


def constant(variant: str, frac: float) -> np.ndarray:
    return np.round(texel(variant, np.full((16, 16), frac)) * 255).astype(np.uint8)


def render(sc: scenes.Scene, variant: str, noise: np.ndarray) -> np.ndarray:
    si = inputs.scene_inputs(sc.name, *RES)
    si = dataclasses.replace(si, scene=sc, gbuffer=scenes.gbuffer(sc, *RES), params=scenes.shader_params(sc, *RES))
    ref = dataclasses.replace(si.reference(), noise=noise)
    return render_variant("hbao", ref, catalog()["hbao"].variants[variant].defines, "float32")


def folded(res: np.ndarray, mask: np.ndarray, py: int, px: int) -> float:
    """The rms of the residual's mean over each (y mod py, x mod px) class: its part of that period."""
    r = np.where(mask, res, np.nan)
    means = [np.nanmean(r[y::py, x::px]) for y in range(py) for x in range(px)]
    return float(np.sqrt(np.nanmean(np.square(means))))


def hatch(variant: str, noises: dict[str, np.ndarray]) -> dict[str, dict]:
    sc = dataclasses.replace(scenes.load("contact"), radius=1.5)
    g = scenes.gbuffer(sc, *RES)
    gt = scenes.ground_truth(sc, *RES, radius=1.5)
    mean = np.mean([render(sc, variant, constant(variant, (k + 0.5) / 32)) for k in range(32)], axis=0)
    ideal = score.blur(mean, g.encoded, BLUR)
    out = {}
    for name, nz in noises.items():
        ao = render(sc, variant, nz)
        res = score.blur(ao, g.encoded, BLUR) - ideal
        s = score.score(ao, gt.ao, gt.stderr, g.encoded, gt.mask, BLUR)
        out[name] = {"rms": float(np.sqrt(np.mean(res[gt.mask] ** 2))), "period16": folded(res, gt.mask, 16, 16),
                     "rows4": folded(res, gt.mask, 4, 1), "max": float(np.abs(res[gt.mask]).max()),
                     "score": s.score, "bias": s.bias}
    return out


def scores(variant: str, noises: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for sn in scenes.list_scenes():
        sc = scenes.load(sn)
        g = scenes.gbuffer(sc, *RES)
        gt = score.ground_truth(sc, *RES)
        for name, nz in noises.items():
            out.setdefault(name, {})[sn] = score.score(render(sc, variant, nz), gt.ao, gt.stderr, g.encoded, gt.mask,
                                                       BLUR).score
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="out")
    a = p.parse_args(argv)
    result = {}
    for v in PERIOD:
        # rows4 is the tile the variant is given (variants.toml `noise`, lutgen.rotation_noise), the same bytes.
        noises = {"random16": lutgen.noise_bytes(16, 0), "bayer4": tile(v, ORDERS["bayer4"]),
                  "rows4": catalog()["hbao"].variants[v].noise_bytes()}
        result[v] = {"contact R=1.5": hatch(v, noises), "scores R=0.5": scores(v, noises)}
        for name, h in result[v]["contact R=1.5"].items():
            sc = result[v]["scores R=0.5"][name]
            print(f"hbao.{v:7} {name:8} contact R=1.5 after the 4x4 blur, vs rotation-averaged: rms {h['rms']:.4f}, "
                  f"period-16 {h['period16']:.4f}, row period-4 {h['rows4']:.4f}, max {h['max']:.3f}; score {h['score']:.4f}"
                  f" | R=0.5 scores " + " ".join(f"{s} {x:.4f}" for s, x in sc.items()), flush=True)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "contact_hatch.json", json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
