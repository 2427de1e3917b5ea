"""Running one cell: inputs, the GPU image, the reference, three comparisons, images on disk."""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

import lutgen
from lutgen.kernels import shader_kernel

from .. import REPO_ROOT, programs, scenes, tools
from ..errors import LutaoError
from ..reference import (
    LutInput,
    ReferenceInputs,
    Sampler,
    mip_chain,
    mip_chain_fixed8,
    render_variant,
    render_with_tolerance,
)
from ..reference.ssao import STAGES
from ..runners.common import DrawInputs, TextureInput
from ..toolchain.variants import load as load_variants
from .cells import Cell, profiles, thresholds
from .compare import compare

LANGUAGE = {"es100": "es100", "es300": "es300", "es300-naga": "es300", "wgsl": "wgsl"}


def profiles_for(cell: Cell) -> list[str]:
    """The device profiles whose constraints this cell meets (language, format, filter, precision)."""
    out = []
    for name, p in profiles().items():
        if p["language"] != LANGUAGE[cell.target]:
            continue
        if cell.lut_format and cell.lut_format not in p["formats"]:
            continue
        if cell.lut_format in p.get("unfilterable", []) and cell.lut_filter != "nearest":
            continue
        if p["fragment_precision"] == "mediump" and cell.precision == "highp":
            continue
        out.append(name)
    return out


GL_INTERNAL = {"rgba4": 0x8056, "rgb5a1": 0x8057}   # sRGB goes through TextureInput.srgb
WGPU_FORMATS = ("rgba8", "srgb8a8", "rgba16f", "rgba32f")
NOISE_SEED = 0


class Unsupported(LutaoError):
    """The runtime cannot represent this configuration; the reason is the message."""


@dataclass
class LutData:
    stored: np.ndarray        # the format's stored values (UNORM ints or floats)
    returned: LutInput        # what a fetch returns, for the reference model


@functools.cache
def _scene_inputs(scene: str, w: int, h: int, noise_size: int = 16):
    s = scenes.load(scene)
    return s, scenes.gbuffer(s, w, h), scenes.shader_params(s, w, h, noise_size=noise_size)


def _noise_bytes(size: int = 16) -> np.ndarray:
    return lutgen.noise_bytes(size, NOISE_SEED)


@functools.cache
def _quirks() -> list[dict]:
    import tomllib
    return tomllib.loads((Path(__file__).with_name("quirks.toml")).read_text()).get("quirk", [])


def quirks_for(renderer_name: str, fmt: str, runtime: str | None = None) -> list[dict]:
    return [q for q in _quirks() if q["renderer"] in renderer_name and fmt in q["formats"]
            and q.get("runtime", runtime) == runtime]


def _bit_replicate(stored: np.ndarray, fmt: str) -> np.ndarray:
    f = lutgen.FORMATS[fmt]
    out = np.empty(stored.shape, dtype=np.float32)
    for c, b in enumerate(f.bits):  # type: ignore[union-attr]
        k = stored[..., c].astype(np.int64)
        wide = k * 255 if b == 1 else (k << (8 - b)) | (k >> (2 * b - 8))
        out[..., c] = wide / 255.0
    return out


def lut_for(cell: Cell, samples: int, renderer_name: str = "", noise_size: int = 16) -> LutData:
    """The LUT a cell uploads, and what its fetches return on this renderer (quirks.toml)."""
    lut = lutgen.bake_lut(lutgen.noise_texture(noise_size, NOISE_SEED), shader_kernel(samples), str(cell.lut_encoding))
    if cell.premultiplied:
        # An engine importing with "alpha is transparency" stores RGB * A.
        lut = lut.copy()
        lut[..., :3] *= np.clip(lut[..., 3:4], 0, 1)
    fmt = str(cell.lut_format)
    stored = lutgen.to_storage(lut, fmt)
    values = lutgen.from_storage(stored, fmt)
    quirks = quirks_for(renderer_name, fmt, cell.runtime)
    if any(q.get("unorm_expand") == "bit_replicate" for q in quirks):
        values = _bit_replicate(stored, fmt)
    arith = next((q["filter_arithmetic"] for q in quirks if "filter_arithmetic" in q), "float")
    filt = "linear" if cell.lut_filter in ("linear", "linear_mips") else "nearest"
    mips = cell.lut_filter == "linear_mips"
    levels = None
    if mips:
        if any(q.get("mip_generation") == "fixed8" for q in quirks):
            levels = mip_chain_fixed8(values)
        else:
            levels = mip_chain(values, lambda v: lutgen.quantize(v, fmt))
    return LutData(stored, LutInput(values, Sampler(filt, "repeat", mips, arith), levels))


def original_for(cell: Cell) -> str:
    """The ssao_reflect variant a LUT cell replaces: same sample count, same noise handling, highp."""
    shaders = load_variants()
    if cell.shader == "ssao_reflect":
        want = {k: v for k, v in shaders[cell.shader].variants[cell.variant].defines.items()
                if k in ("SAMPLES", "NOISE_MODE")}
    else:
        d = shaders[cell.shader].variants[cell.variant].defines
        want = {}
        if d.get("SAMPLES", 16) != 16:
            want["SAMPLES"] = d["SAMPLES"]
        if cell.lut_encoding and lutgen.ENCODINGS[cell.lut_encoding].mirror == "normalized":
            want["NOISE_MODE"] = 1
    for name, v in shaders["ssao_reflect"].variants.items():
        if v.defines == want and not v.fp16emu:
            return name
    return "default"


def _upload(cell: Cell, lut: LutData) -> TextureInput:
    fmt = str(cell.lut_format)
    f = lutgen.FORMATS[fmt]
    s = lut.returned.sampler
    kw = {"filter": s.filter, "mips": s.mips, "wrap": "repeat"}
    if cell.runtime == "wgpu" and fmt not in WGPU_FORMATS:
        raise Unsupported(f"WebGPU has no {fmt} texture format (no 4444/5551 formats in the spec)")
    if f.is_float:
        return TextureInput(lut.stored.astype(f.float_dtype), **kw)
    # UNORM: upload 8-bit values that the driver converts back to exactly the stored integers.
    maxv = np.array([(1 << b) - 1 for b in f.bits], dtype=np.float64)  # type: ignore[union-attr]
    data = np.floor(lut.stored / maxv * 255 + 0.5).astype(np.uint8)
    # RGBA4/RGB5_A1 go to GL as sized internal formats, so the driver stores 4/5 bits for real.
    return TextureInput(data, srgb=f.srgb, internal_format=GL_INTERNAL.get(fmt), **kw)


def _runner(runtime: str):
    if runtime == "gl":
        from ..runners import gl
        return gl
    from ..runners import wgpu_runner
    return wgpu_runner


def renderer(runtime: str) -> str:
    r = _runner(runtime)
    return r.renderer_string() if runtime == "gl" else r.adapter_string()


def _save(path: Path, img: np.ndarray) -> str:
    """Row 0 = bottom in memory; files are top-down."""
    path.parent.mkdir(parents=True, exist_ok=True)
    a = np.ascontiguousarray(np.clip(np.nan_to_num(img, nan=1.0), 0, 1)[::-1].astype(np.float32))
    if a.ndim == 2:
        a = np.repeat(a[..., None], 3, axis=2)
    buf = oiio.ImageBuf(a)
    if not buf.write(str(path), "uint8"):
        raise LutaoError(f"{path}: OpenImageIO could not write it: {buf.geterror()}")
    return str(path)


def heat(diff: np.ndarray, scale: float = 0.25) -> np.ndarray:
    from matplotlib import colormaps
    return colormaps["inferno"](np.clip(np.nan_to_num(diff, nan=1.0) / scale, 0, 1))[..., :3]


def _draw(cell: Cell, shader: str, variant: str, inputs: DrawInputs, frag_override: str | None = None):
    prog = programs.load(shader, variant, cell.target, frag_override=Path(frag_override) if frag_override else None)
    return _runner(cell.runtime).render(prog, inputs)


@functools.cache
def _original(variant: str, target: str, scene: str, w: int, h: int, noise_size: int = 16) -> np.ndarray:
    """The original algorithm on the same renderer, over the same noise texture."""
    c = Cell("ssao_reflect", variant, target, None, None, None, False, scene, (w, h))
    return _draw(c, "ssao_reflect", variant, _draw_inputs(c, None, noise_size))[..., 0]


def _draw_inputs(cell: Cell, lut_tex: TextureInput | None, noise_size: int = 16) -> DrawInputs:
    _, gb, params = _scene_inputs(cell.scene, *cell.resolution, noise_size)
    tex = {"_CameraDepthNormalsTexture": TextureInput(gb.encoded),
           "_NoiseTex": TextureInput(_noise_bytes(noise_size), wrap="repeat")}
    if lut_tex is not None:
        tex["_SampleTex"] = lut_tex
    return DrawInputs(cell.resolution[0], cell.resolution[1], tex, dict(params))


def run_cell(cell: Cell, out: Path) -> dict[str, object]:
    """Everything one cell records. Raises only on harness bugs; GPU failures become statuses."""
    variant = load_variants()[cell.shader].variants[cell.variant]
    th = thresholds()
    w, h = cell.resolution
    ns = int(variant.defines.get("NOISE_SIZE", 16))
    scene, gb, params = _scene_inputs(cell.scene, w, h, ns)
    rec: dict[str, object] = cell.to_json() | {
        "cell": cell.id, "algorithm": cell.algorithm, "precision": cell.precision, "runtime": cell.runtime,
        "profile": profiles_for(cell),
        "defines": variant.defines, "tool_versions": tools.versions()}
    fpath = Path(cell.frag_override) if cell.frag_override else \
        programs.stage_path(REPO_ROOT, cell.shader, cell.variant, cell.target, "frag")
    rec["shader_file"] = str(fpath.relative_to(REPO_ROOT)) if fpath.is_relative_to(REPO_ROOT) else str(fpath)
    rec["shader_sha256"] = hashlib.sha256(fpath.read_bytes()).hexdigest() if fpath.is_file() else None
    try:
        rec["renderer"] = renderer(cell.runtime)
    except LutaoError as e:
        return rec | {"status": "unsupported", "explanation": str(e)}
    lut = None
    lut_tex = None
    if cell.shader == "ssao_lut":
        samples = int(variant.defines.get("SAMPLES", 16))
        lut = lut_for(cell, samples, str(rec["renderer"]), ns)
        try:
            lut_tex = _upload(cell, lut)
        except Unsupported as e:
            return rec | {"status": "unsupported", "explanation": str(e)}
    inputs = _draw_inputs(cell, lut_tex, ns)
    try:
        img = _draw(cell, cell.shader, cell.variant, inputs, cell.frag_override)[..., 0]
    except LutaoError as e:
        return rec | {"status": "compile_error", "explanation": str(e).splitlines()[0][:300], "log": str(e)}
    ref_prec = "binary16" if variant.fp16emu else "float32"
    rinp = ReferenceInputs(gb.encoded, _noise_bytes(ns), params, w, h)
    ref, ambiguous = render_with_tolerance(cell.shader, rinp, variant.defines, ref_prec,
                                           lut.returned if lut else None)
    geo = gb.mask
    t = th["vs_reference"]
    m_ref = compare(img, ref, t["fail"], t["warn"], ~ambiguous)
    m_ref["ambiguous_percent"] = 100.0 * float(ambiguous.mean())
    rec["original_variant"] = original_for(cell)
    original = _original(str(rec["original_variant"]), cell.target, cell.scene, w, h, ns)
    to = th["vs_original"]
    m_orig = compare(img, original, to["fail"], to["fail"] / 2, geo)
    gt = scenes.ground_truth(scene, w, h)
    tg = th["vs_ground_truth"]
    m_gt = compare(img, gt.ao.astype(np.float32), tg["fail"], tg["warn"], geo)
    metrics = {"vs_reference": m_ref, "vs_original": m_orig, "vs_ground_truth": m_gt}
    if cell.target == "es300-naga" and not cell.frag_override:
        # The second translator against the first, same renderer and inputs.
        other = Cell(**(cell.to_json() | {"target": "es300", "resolution": cell.resolution}))
        m = compare(img, _draw(other, cell.shader, cell.variant, inputs)[..., 0], t["fail"], t["warn"])
        metrics["vs_spirv_cross"] = m
    if cell.precision != "highp" or variant.defines.get("PRECISION_MEDIUMP"):
        # What mediump would do on a GPU that honours it: the binary16 model against the float32 one.
        # The reference already computed is one of the two; only the other is rendered here.
        lr = lut.returned if lut else None
        other_prec = "float32" if ref_prec == "binary16" else "binary16"
        other = render_variant(cell.shader, rinp, variant.defines, other_prec, lr)
        r16, r32 = (ref, other) if ref_prec == "binary16" else (other, ref)
        metrics["mediump_vs_highp_model"] = compare(r16, r32, t["fail"], t["warn"], geo)
        # Which part of the shader mediump changes the image through: one stage at binary16 at a time.
        metrics["mediump_by_stage"] = {
            stage: compare(render_variant(cell.shader, rinp, variant.defines, {stage: "binary16"}, lr), r32,
                           t["fail"], t["warn"], geo)
            for stage in STAGES if stage != "alpha" or cell.shader == "ssao_lut"}
    passed = m_ref["fail_percent"] <= t["fail_percent"] and np.all(np.isfinite(img))
    status = "pass" if passed else "fail"
    if passed:
        explanation = ""
    else:
        explanation = (f"{m_ref['fail_percent']:.2f}% of pixels differ from the reference model by more "
                       f"than {t['fail']} (allowed {t['fail_percent']}%), max {m_ref['max']:.3f}")
        gap = [q for q in quirks_for(str(rec["renderer"]), str(cell.lut_format), cell.runtime)
               if q.get("unmodelled_filter") == cell.lut_filter]
        if gap:
            explanation += f"; known model gap, not a port bug: {gap[0]['why']}"
    if m_orig["mean"] <= to["faithful_mean"] and m_orig["fail_percent"] <= to["faithful_percent"]:
        verdict = "faithful"
    elif m_orig["mean"] <= to["degraded_mean"]:
        verdict = "degraded"
    else:
        verdict = "broken"
    base = out / "images" / cell.id
    images = {"gpu": _save(base.with_name(cell.id + ".gpu.png"), img),
              "reference": _save(base.with_name(cell.id + ".ref.png"), ref),
              "diff": _save(base.with_name(cell.id + ".diff.png"), heat(np.abs(img - ref))),
              "original": _save(base.with_name(cell.id + ".orig.png"), original),
              "ground_truth": _save(base.with_name(cell.id + ".gt.png"), gt.ao)}
    np.save(base.with_name(cell.id + ".gpu.npy"), img.astype(np.float32))
    images = {k: str(Path(v).relative_to(out)) for k, v in images.items()}
    return rec | {"status": status, "verdict": verdict, "explanation": explanation, "metrics": metrics,
                  "images": images, "image_sha256": hashlib.sha256(img.astype(np.float32).tobytes()).hexdigest()}
