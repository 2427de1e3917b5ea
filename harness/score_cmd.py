"""`lutao score IMAGE --scene S`: anyone's AO image against ray-cast ground truth and the original
algorithm, with the matrix's metrics and headline score (stages/score.py), beside what the original
itself and a blank (all 1) image score on the same scene."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import lutgen

from . import scenes
from .errors import LutaoError
from .stages import compare, inputs, oracle, score, verdict
from .toolchain.variants import catalog

# The sides an image may have. Above: the ground truth and the eight-seed noise floor grow with the
# pixel count (a 4100x4100 image was still computing after 300 s); below: too few pixels for the
# blur and the structural score to mean anything (a 1x1 image "beat" the original).
MIN_SIDE, MAX_SIDE = 16, 4096


def read_ao(path: Path) -> np.ndarray:
    """The first channel of an image file (top row first), as (H, W) float with row 0 = bottom."""
    import OpenImageIO as oiio

    from .files import link_problem
    from .stages.artifacts import read_pixels
    link = link_problem(path)
    if link:
        raise LutaoError(f"{path}: is {link}; give the image file itself")
    if path.is_dir():
        raise LutaoError(f"{path}: is a folder; give one image file (an AO image, e.g. a PNG or EXR)")
    if not path.exists():
        raise LutaoError(f"{path}: no such file; give an AO image file")
    inp = oiio.ImageInput.open(str(path)) if path.is_file() else None
    if inp is not None:         # the size from the header, before any pixel is read
        w, h = inp.spec().width, inp.spec().height
        inp.close()
        if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
            raise LutaoError(f"{path}: is {w}x{h}; lutao score takes images of {MIN_SIDE} to {MAX_SIDE} pixels a "
                             "side: scale it into that range (or export the scene at such a --resolution)")
    a = read_pixels(path)[0].astype(np.float64)   # the AO is the first channel, as written
    a = a[..., 0] if a.ndim == 3 else a
    if not np.all(np.isfinite(a)):
        raise LutaoError(f"{path}: holds NaN or infinity; an AO image is in [0, 1]")
    if a.min() < 0.0 or a.max() > 1.0:
        raise LutaoError(f"{path}: its first channel spans {a.min():.3g}..{a.max():.3g}; an AO image is in [0, 1] "
                         "(1 = unoccluded): rescale it before scoring")
    return a[::-1]


def _vs_original(img: np.ndarray, floor: oracle.Floor, si: inputs.SceneInputs) -> dict[str, object]:
    to = verdict.thresholds()["vs_original"]
    m = si.gbuffer.mask
    fs = compare.floor_stats(floor.images, floor.blurred, m)
    # Seed 0 of the floor is the original under the matrix's noise texture, already blurred.
    orig, bo = floor.images[0].astype(np.float64), floor.blurred[0].astype(np.float64)
    v = verdict.vs_original(img, orig, score.blur(img, si.gbuffer.encoded, to["blur_size"]), bo, m, fs)
    raw, blurred, v = v["raw"], v["blurred"], v["verdicts"]
    return {"raw": raw, "blurred": blurred, "floor_bound_raw": fs["bound_raw"],
            "floor_bound_blurred": fs["bound_blurred"], "verdict": v["verdict"], "verdicts": {k: v[k] for k in ("raw", "blurred")}}


def score_image(path: Path, scene: str, resolution: tuple[int, int] | None = None) -> dict[str, object]:
    """Everything `lutao score` reports, as one JSON-able object; `score` is the headline number."""
    img = read_ao(path)
    h, w = img.shape
    if resolution is not None and resolution != (w, h):
        raise LutaoError(f"{path}: is {w}x{h}, not the --resolution {resolution[0]}x{resolution[1]} given")
    si = inputs.scene_inputs(scene, w, h)
    gt = score.ground_truth(si.scene, w, h)
    to = verdict.thresholds()["vs_original"]
    floor = oracle.noise_floor(catalog()["ssao_reflect"].variants["default"], si, to["floor_seeds"], to["blur_size"])
    orig = floor.images[0].astype(np.float64)
    args = (gt.ao, gt.stderr, si.gbuffer.encoded, gt.mask, to["blur_size"])
    yours = score.score(img, *args)
    return {"score": yours.score, "image": str(path), "scene": scene, "resolution": [w, h],
            "metrics": yours.to_json(), "original": score.score(orig, *args).to_json(),
            "blank": score.score(np.ones_like(img), *args).to_json(), "vs_original": _vs_original(img, floor, si),
            "ground_truth": {"rays": gt.rays, "pixels": int(gt.mask.sum()), "stderr_max": float(gt.stderr[gt.mask].max())},
            "noise": {"size": si.noise_size, "seed": inputs.NOISE_SEED, "texture": "lutgen.noise_bytes",
                      "lutgen_version": lutgen.__version__}}


def table(r: dict) -> str:
    rows = [("image", r["metrics"]), ("original (lutao's model)", r["original"]), ("blank (all 1)", r["blank"])]
    out = [f"{r['image']} on {r['scene']} at {r['resolution'][0]}x{r['resolution'][1]} "
           f"(ground truth: {r['ground_truth']['pixels']} pixels, {r['ground_truth']['rays']} rays, "
           f"standard error <= {r['ground_truth']['stderr_max']:.3f})", "",
           f"{'':26} {'score':>7} {'|err|':>7} {'bias':>7} {'|err| blurred':>14} {'r blurred':>10}"]
    for name, m in rows:
        out.append(f"{name:26} {m['score']:7.3f} {m['mean_abs']:7.3f} {m['bias']:+7.3f} {m['mean_abs_blurred']:14.3f} "
                   f"{m['correlation_blurred']:10.3f}")
    v = r["vs_original"]
    out += ["", f"against the original: {v['raw']['mean']:.3f} mean |difference| (noise floor {v['floor_bound_raw']:.3f}), "
                f"{v['blurred']['mean']:.3f} after the blur (floor {v['floor_bound_blurred']:.3f}): {v['verdict']}",
            "score: structural error, mean |blur(AO) - GT| + (1 - r) std(GT); lower is better"]
    return "\n".join(out)


def run(image: str, scene: str, resolution: tuple[int, int] | None, as_json: bool) -> str:
    if not scene.strip():
        raise LutaoError(f"--scene is empty: give one of {', '.join(scenes.list_scenes())}")
    scenes.load(scene)      # an unknown scene is named before the image is read
    r = score_image(Path(image), scene, resolution)
    return json.dumps(r, indent=1) if as_json else table(r)
