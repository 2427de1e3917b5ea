"""`lutao stability`: sweep the conditions under which each method breaks; table the boundary.

The sweeps run the NumPy reference model, which the conformance matrix checks against llvmpipe and
lavapipe cell by cell, so thousands of configurations take seconds. Error is the mean |AO - ray-cast
ground truth| over geometry pixels unless a sweep says otherwise; a method's boundary is the first
parameter value at which its error passes the sweep's threshold (None: it never does).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import lutgen
from lutgen.kernels import shader_kernel

from .. import scenes
from ..files import atomic_path, atomic_write
from ..reference import LutInput, ReferenceInputs, Sampler, render_lut, render_reflect
from ..scenes.scene import Camera, Scene
from ..toolchain.variants import SIGN_DECODE

METHODS = {
    "original": ("ssao_reflect", {}, None),
    "lut-paper": ("ssao_lut", {}, "paper"),
    "lut-corrected": ("ssao_lut", {"LUT_ADDRESSING": 1}, "normalized"),
}


@dataclass
class Sweep:
    name: str
    parameter: str
    values: list[float]
    errors: dict[str, list[float]]
    threshold: float
    metric: str
    note: str

    def fails_at(self, method: str) -> list[float]:
        """The parameter values at which a method's error passes the threshold (or is not finite)."""
        return [v for v, e in zip(self.values, self.errors[method], strict=True)
                if not np.isfinite(e) or e > self.threshold]

    def boundary(self) -> dict[str, float | None]:
        """Per method, the first failing parameter value; None where it never fails."""
        return {m: min(self.fails_at(m), default=None) for m in self.errors}

    def to_json(self) -> dict:
        return {"name": self.name, "parameter": self.parameter, "values": self.values,
                "errors": {k: [None if not np.isfinite(e) else float(e) for e in v] for k, v in self.errors.items()},
                "threshold": self.threshold, "metric": self.metric, "boundary": self.boundary(),
                "fails_at": {m: self.fails_at(m) for m in self.errors}, "note": self.note}


def lut_defines(enc: str, **defines: int) -> dict[str, int]:
    """The ssao_lut defines that read a LUT of encoding `enc`: its SIGN_DECODE, plus `defines`."""
    return {**defines, "SIGN_DECODE": SIGN_DECODE[lutgen.ENCODINGS[enc].shader_decode]}


def _lut(enc: str, fmt: str = "rgba8", filt: str = "nearest", noise: np.ndarray | None = None) -> LutInput:
    n = lutgen.noise_texture(16, 0) if noise is None else noise.astype(np.float64) / 255.0
    lut = lutgen.bake_lut(n, shader_kernel(16), enc)
    return LutInput(lutgen.quantize(lut, fmt), Sampler(filt, "repeat", False))


def _render(method: str, inp: ReferenceInputs, precision: str = "float32", lut: LutInput | None = None,
            noise_for_lut: np.ndarray | None = None) -> np.ndarray:
    shader, defines, enc = METHODS[method]
    if shader == "ssao_reflect":
        return render_reflect(inp, defines, precision)
    return render_lut(inp, lut or _lut(str(enc), noise=noise_for_lut), lut_defines(str(enc), **defines), precision)


def _err(ao: np.ndarray, gt: np.ndarray, mask: np.ndarray) -> float:
    d = np.abs(ao - gt)[mask]
    return float("nan") if not np.all(np.isfinite(d)) else float(d.mean())


def _plane_scene(depth: float, tilt_deg: float, far: float = 10.0) -> Scene:
    t = np.radians(tilt_deg)
    n = np.array([0.0, np.sin(t), np.cos(t)])
    cam = Camera(np.zeros(3), np.array([0.0, 0.0, -1.0]), 50.0, 0.05, far)
    prim = {"type": "plane", "point": np.array([0.0, 0.0, -depth * far]), "normal": n}
    return Scene("plane", "", cam, (prim,), 0.5, f"plane {depth} {tilt_deg} {far}")


def _open_plane_error(method: str, depth: float, tilt: float, res: int, precision: str = "float32") -> float:
    sc = _plane_scene(depth, tilt)
    gb = scenes.gbuffer(sc, res, res)
    inp = ReferenceInputs(gb.encoded, lutgen.noise_bytes(16, 0), scenes.shader_params(sc, res, res), res, res)
    ao = _render(method, inp, precision)
    return _err(ao, np.ones_like(ao), gb.mask)   # an open plane is unoccluded: AO = 1


def sweep_depth(res: int, quick: bool) -> Sweep:
    depths = [0.01, 0.02, 0.05, 0.2, 0.5, 0.8, 0.95, 0.99] if not quick else [0.01, 0.05, 0.2, 0.8, 0.99]
    errs = {m: [_open_plane_error(m, d, 30.0, res) for d in depths] for m in METHODS}
    return Sweep("depth", "depth of a 30-degree plane (0..1 of far)", depths, errs, 0.05,
                 "false occlusion on an open plane (ground truth AO = 1)",
                 "near 0 the screen radius _SampleRange/2048/depth grows without bound; near far the "
                 "depth codec's two bytes and the far plane meet")


def sweep_normals(res: int, quick: bool) -> Sweep:
    tilts = [0.0, 30.0, 60.0, 75.0, 85.0, 89.0] if not quick else [0.0, 60.0, 85.0, 89.0]
    errs = {m: [_open_plane_error(m, 0.3, t, res) for t in tilts] for m in METHODS}
    return Sweep("normals", "plane tilt from facing the camera (degrees)", tilts, errs, 0.05,
                 "false occlusion on an open plane (ground truth AO = 1)",
                 "towards grazing, neighbouring depths differ by more than _Falloff and the plane occludes itself")


def sweep_mediump(res: int, quick: bool) -> Sweep:
    depths = [0.01, 0.05, 0.2, 0.5, 0.8, 0.95] if not quick else [0.01, 0.2, 0.8]
    errs: dict[str, list[float]] = {}
    for m in METHODS:
        row = []
        for d in depths:
            sc = _plane_scene(d, 20.0)
            gb = scenes.gbuffer(sc, res, res)
            inp = ReferenceInputs(gb.encoded, lutgen.noise_bytes(16, 0), scenes.shader_params(sc, res, res), res, res)
            a16, a32 = _render(m, inp, "binary16"), _render(m, inp, "float32")
            row.append(float(np.abs(a16 - a32)[gb.mask].mean()))
        errs[m] = row
    return Sweep("mediump", "depth of a 20-degree plane (0..1 of far)", depths, errs, 0.02,
                 "mean |binary16 - float32| AO",
                 "mediump rounds the decoded depth to 11 bits: depth differences below its step vanish or jump")


def sweep_radius(res: int, quick: bool) -> Sweep:
    ks = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0] if not quick else [0.25, 1.0, 4.0]
    base = scenes.load("crease")
    errs: dict[str, list[float]] = {m: [] for m in METHODS}
    for k in ks:
        sc = Scene(base.name, base.doc, base.camera, base.primitives, base.radius * k, base.source + f"\n#k={k}")
        gb = scenes.gbuffer(sc, res, res)
        gt = scenes.ground_truth(sc, res, res, rays=400 if quick else 2500)
        inp = ReferenceInputs(gb.encoded, lutgen.noise_bytes(16, 0), scenes.shader_params(sc, res, res), res, res)
        for m in METHODS:
            errs[m].append(_err(_render(m, inp), gt.ao, gb.mask))
    return Sweep("radius", "sample radius (x the scene's 0.5 world units)", ks, errs, 0.15,
                 "mean |AO - ground truth| on crease", "large radii leave the screen and sample across depth edges")


def sweep_resolution(quick: bool) -> Sweep:
    sizes = [(48, 48), (96, 96), (192, 108), (256, 144), (128, 128)] if not quick else [(48, 48), (96, 54), (128, 128)]
    base = scenes.load("crease")
    errs: dict[str, list[float]] = {m: [] for m in METHODS if m != "original"}
    for w, h in sizes:
        gb = scenes.gbuffer(base, w, h)
        inp = ReferenceInputs(gb.encoded, lutgen.noise_bytes(16, 0), scenes.shader_params(base, w, h), w, h)
        orig = _render("original", inp)
        for m in errs:
            errs[m].append(_err(_render(m, inp), orig, gb.mask))
    return Sweep("resolution", "frame width (px); aspect varies: 1:1, 16:9", [float(w) for w, _ in sizes], errs, 0.02,
                 "mean |LUT - original| on crease",
                 "the paper's addressing stretches one 16x16 tile over the screen, so its noise depends on "
                 "resolution and aspect; tiled addressing follows the original at any size")


def sweep_edges(res: int, quick: bool) -> Sweep:
    base = scenes.load("crease")
    gb = scenes.gbuffer(base, res, res)
    gt = scenes.ground_truth(base, res, res)
    inp = ReferenceInputs(gb.encoded, lutgen.noise_bytes(16, 0), scenes.shader_params(base, res, res), res, res)
    bands = [2.0, 4.0, 8.0, 16.0]
    yy, xx = np.mgrid[0:res, 0:res]
    edge = np.minimum(np.minimum(xx, res - 1 - xx), np.minimum(yy, res - 1 - yy))
    errs: dict[str, list[float]] = {}
    for wrap in ("clamp", "repeat"):
        ao = _render("original", replace(inp, gbuffer_sampler=Sampler("nearest", wrap, False)))
        errs[f"original, G-buffer {wrap}"] = [_err(ao, gt.ao, gb.mask & (edge < b)) for b in bands]
    return Sweep("edges", "distance from the screen edge (px, band)", bands, errs, 0.15,
                 "mean |AO - ground truth| inside the band",
                 "samples leaving the screen read the edge texel (clamp) or the opposite side (repeat)")


def sweep_storage(res: int, quick: bool) -> Sweep:
    base = scenes.load("crease")
    w, h = res * 5 // 3, res * 15 // 16   # between-texel sampling, as at 160x90
    gb = scenes.gbuffer(base, w, h)
    inp = ReferenceInputs(gb.encoded, lutgen.noise_bytes(16, 0), scenes.shader_params(base, w, h), w, h)
    orig = _render("original", inp)
    configs = [("rgba8", "nearest"), ("srgb8a8", "nearest"), ("rgba16f", "nearest"), ("rgb5a1", "nearest"),
               ("rgba4", "nearest"), ("rgba8", "linear")]
    errs: dict[str, list[float]] = {}
    for enc in ("normalized", "biased"):
        row = []
        for fmt, filt in configs:
            row.append(_err(render_lut(inp, _lut(enc, fmt, filt), lut_defines(enc, LUT_ADDRESSING=1)), orig, gb.mask))
        errs[f"tiled LUT, {enc} encoding"] = row
    return Sweep("storage", "LUT storage: " + ", ".join(f"{i}={f}/{fl}" for i, (f, fl) in enumerate(configs)),
                 [float(i) for i in range(len(configs))], errs, 0.02, "mean |LUT - original|",
                 "the alpha sign code needs 8 alpha bits and exact sampling")


def sweep_noise(res: int, quick: bool) -> Sweep:
    base = scenes.load("crease")
    gb = scenes.gbuffer(base, res, res)
    params = scenes.shader_params(base, res, res)
    counts = [0, 1, 4, 16] if quick else [0, 1, 2, 4, 8, 16, 64]
    errs: dict[str, list[float]] = {m: [] for m in ("original", "lut-paper")}
    clean_inp = ReferenceInputs(gb.encoded, lutgen.noise_bytes(16, 3), params, res, res)
    clean = {m: _render(m, clean_inp, noise_for_lut=lutgen.noise_bytes(16, 3)) for m in errs}
    for k in counts:
        noise = lutgen.noise_bytes(16, 3).copy().reshape(-1, 3)
        noise[np.random.default_rng(k).choice(len(noise), k, replace=False)] = 0   # black texels
        noise = noise.reshape(16, 16, 3)
        inp = ReferenceInputs(gb.encoded, noise, params, res, res)
        for m in errs:
            ao = _render(m, inp, noise_for_lut=noise)
            bad = ~np.isfinite(ao) | (np.abs(ao - clean[m]) > 1.0 / 16)
            errs[m].append(100.0 * float(bad[gb.mask].mean()))
    return Sweep("noise", "black (0,0,0) texels in the 16x16 noise texture", [float(c) for c in counts], errs, 0.5,
                 "% of pixels changed by more than one sample (or NaN) against clean noise",
                 "the original normalizes the noise colour: a black texel is 0/0, its rays are NaN and the "
                 "G-buffer is read at a NaN coordinate (the model reads texel 0, as llvmpipe does); the "
                 "paper's raw-colour bake reflects about the zero vector, i.e. not at all; a normalized "
                 "bake refuses (lutgen raises ValueError)")


def run(out: Path, quick: bool = False) -> list[dict]:
    res = 48 if quick else 96
    sweeps = [sweep_depth(res, quick), sweep_normals(res, quick), sweep_mediump(res, quick), sweep_radius(res, quick),
              sweep_resolution(quick), sweep_edges(res, quick), sweep_storage(res, quick), sweep_noise(res, quick)]
    data = [s.to_json() for s in sweeps]
    atomic_write(out / "stability.json", json.dumps(data, indent=1) + "\n")
    plot(sweeps, out / "stability.png")
    return data


def plot(sweeps: list[Sweep], path: Path) -> None:
    cols = 4
    rows = (len(sweeps) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.8 * rows), squeeze=False)
    for ax, s in zip(axes.ravel(), sweeps, strict=False):
        for m, errs in s.errors.items():
            e = np.array([np.nan if x is None else x for x in errs], dtype=float)
            ax.plot(s.values, e, "o-", label=m, ms=4)
        ax.axhline(s.threshold, color="red", lw=0.8, ls=":", label="threshold")
        for b in s.boundary().values():
            if b is not None:
                ax.axvline(b, color="grey", lw=0.6, ls="--")
        ax.set_title(s.name, fontsize=10)
        ax.set_xlabel(s.parameter, fontsize=7)
        ax.set_ylabel(s.metric, fontsize=7)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=6)
    for ax in axes.ravel()[len(sweeps):]:
        ax.axis("off")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
