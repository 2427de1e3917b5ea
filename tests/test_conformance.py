"""`lutao matrix --shader/--src/--programs` (issue 22, part 4): shaders of other people's style drawn
on every target here and judged against each other, golden images and NumPy models; planted changes
of a real port bug's size (a constant 1% off in one target, a one-texel offset, one sample of
sixteen dropped, a 2% exposure error in a model, a golden image one texel off) fail exactly the
target they are in; precision by package policy; bad requests refused by name."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from .checkout import REPO_ROOT
from .conftest import lutao

SHADERS = Path(__file__).with_name("shaders")
W, H = 64, 48
# Its loop runs TapCount times (a uniform): GLSL ES 1.00's Appendix A cannot express it, so a run
# that should pass names the targets it can reach (an unbuilt target is a failing row of the run).
REACH = ["--target", "es300", "--target", "es300-naga", "--target", "wgsl", "--target", "wgsl-unroll"]
TONEMAP = ["--shader", str(SHADERS / "tonemap.hlsl"), "--entry", "PSMain", "--uniform", "Exposure=0.5",
           "--uniform", "WhitePoint=4", "--uniform", "TapCount=3", "--uniform", f"TexelSize={1 / W!r},{1 / H!r}"]


def _images(root: Path) -> dict[str, Path]:
    """Seeded inputs: an HDR image with detail at every texel (a one-texel shift shows), an 8-bit
    one of noise, an 8-bit gradient."""
    root.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(22)
    y, x = np.mgrid[0:H, 0:W]
    hdr = np.stack([x / W * 2.0, y / H * 1.5, 0.5 + 0.5 * np.sin(x * 0.3) * np.cos(y * 0.2), np.ones((H, W))], -1)
    hdr[..., :3] += rng.uniform(0, 0.5, (H, W, 3))
    ldr = (rng.uniform(0, 1, (H, W, 4)) * 255).round().astype(np.uint8)
    ldr[..., 3] = 255
    smooth = np.stack([x / W, y / H, 0.5 * np.ones((H, W)), np.ones((H, W))], -1)
    paths = {"hdr": root / "hdr.exr", "ldr": root / "ldr.png", "smooth": root / "smooth.png"}
    assert oiio.ImageBuf(smooth.astype(np.float32)).write(str(paths["smooth"]), "uint8")
    assert oiio.ImageBuf(hdr.astype(np.float32)).write(str(paths["hdr"]), "half")
    assert oiio.ImageBuf(ldr).write(str(paths["ldr"]))
    return paths


def _records(out: Path) -> dict[str, dict]:
    return {r["key"]: r for r in json.loads((out / "results.json").read_text())["records"]}


def _run(*args: str, cwd: Path = REPO_ROOT):
    r = lutao("matrix", *args, cwd=cwd)
    assert "Traceback" not in r.stderr, r.stderr
    return r


@pytest.mark.parametrize("case", ["tonemap", "bloom", "lod_fetch"])
def test_other_peoples_shaders_pass_on_every_target_they_reach(gl_ok: None, wgpu_ok: None, tmp_path: Path,
                                                               case: str) -> None:
    img = _images(tmp_path / "in")
    args = {"tonemap": [*TONEMAP, "--input", f"SceneColor={img['hdr']}"],
            "bloom": ["--shader", str(SHADERS / "bloom.hlsl"), "--entry", "FragUpsample", "--define", "HIGH_QUALITY=true",
                      "--input", f"SceneColor={img['ldr']}", "--input", f"BloomLow={img['hdr']}",
                      "--uniform", "TexelSize=0.013,0.017,64,48", "--uniform", "Intensity=0.7"],
            "lod_fetch": ["--shader", str(SHADERS / "lod_fetch.hlsl"), "--entry", "Main", "--input", f"Source={img['ldr']}",
                          "--uniform", "Offset=0.013,0.021", "--uniform", "Lod=0", "--sampler", "PointClamp=nearest"]}[case]
    r = _run(*args, "--out", str(tmp_path / "run"))
    recs = _records(tmp_path / "run")
    if case == "tonemap":
        # ES 1.00 cannot take its uniform-bound loop: a row that says so, and the run does not pass.
        assert r.returncode == 1 and recs.pop("tonemap.default.es100")["status"] == "not_built", r.stdout
        assert "trip count is known only at run time" in _records(tmp_path / "run")["tonemap.default.es100"]["reason"]
    else:
        assert r.returncode == 0, r.stdout + r.stderr
    reached = {"tonemap": {"es300", "es300-naga", "wgsl", "wgsl-unroll"}}.get(case, {"es100", "es300", "es300-naga",
                                                                                      "wgsl", "wgsl-unroll"})
    assert {r["target"] for r in recs.values()} == reached
    for k, rec in recs.items():
        if case == "lod_fetch" and k == "lod_fetch.default.es100":
            # Its manifest lists GL_EXT_shader_texture_lod; llvmpipe's GLES2 path has not got it
            # (WebGL 1 has it once enabled: the @webgl1 row is drawn and judged like the others).
            assert rec["status"] == "unsupported" and "GL_EXT_shader_texture_lod" in rec["reason"]
            continue
        assert rec["status"] == "pass", (k, rec)
        d = rec["checks"]["differential"]
        assert d["verdict"] == "pass" and len(d["against"]) >= 3 and Path(rec["images"]["exr"]).is_file()
    # The images are the shader's, not blank: the tonemap's output spans its range.
    any_exr = next(iter(recs.values()))["images"]["exr"] if case != "lod_fetch" else recs["lod_fetch.default.wgsl"]["images"]["exr"]
    px = oiio.ImageBuf(any_exr).get_pixels()
    assert px[..., :3].std() > 0.05


def _build(tmp_path: Path, *shader_args: str) -> Path:
    out = tmp_path / "build"
    r = lutao("build", *shader_args, "--out", str(out), "--keep-going")
    assert r.returncode in (0, 4), r.stderr
    return out


def _plant(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1))


BLOOM = ["--uniform", "TexelSize=0.013,0.017,64,48", "--uniform", "Intensity=0.7"]


@pytest.mark.parametrize("plant", ["constant_wgsl", "texel_es300"])
def test_a_planted_one_line_change_fails_its_target_only(gl_ok: None, wgpu_ok: None, tmp_path: Path, plant: str) -> None:
    img = _images(tmp_path / "in")
    if plant == "constant_wgsl":       # one of ACES's constants 1% off, in one target
        build = _build(tmp_path, "--shader", str(SHADERS / "tonemap.hlsl"), "--entry", "PSMain")
        _plant(build / "wgsl" / "tonemap.wgsl", "2.51f", "2.5351f")
        key, args = "tonemap.default.wgsl", [*TONEMAP[4:], "--input", f"SceneColor={img['hdr']}"]
    else:                              # the bloom read one texel to the right, in one target
        build = _build(tmp_path, "--shader", str(SHADERS / "bloom.hlsl"), "--entry", "FragUpsample")
        _plant(build / "glsl_es" / "bloom.es300.frag", "SPIRV_Cross_CombinedBloomLowBilinearClamp, v_TEXCOORD0)",
               "SPIRV_Cross_CombinedBloomLowBilinearClamp, v_TEXCOORD0 + vec2(1.0 / 64.0, 0.0))")
        key = "bloom.default.es300"
        args = [*BLOOM, "--input", f"SceneColor={img['ldr']}", "--input", f"BloomLow={img['hdr']}"]
    r = _run("--programs", str(build), *args, "--out", str(tmp_path / "run"))
    assert r.returncode == 1, r.stdout + r.stderr
    recs = _records(tmp_path / "run")
    # The planted file fails on every runtime that draws it (llvmpipe or lavapipe, and the browser's).
    assert {k for k, v in recs.items() if v["status"] == "fail"} == {k for k in recs if k.split("@")[0] == key}, \
        {k: v["status"] for k, v in recs.items()}
    assert sum(1 for k in recs if k.split("@")[0] == key) == 2
    assert key in r.stdout and Path(recs[key]["images"]["diff"]).is_file()


@pytest.mark.parametrize("plant", ["naga_everywhere", "only_spirv_cross_target"])
def test_a_translator_wide_disagreement_fails_both_translators(gl_ok: None, wgpu_ok: None, tmp_path: Path,
                                                               plant: str) -> None:
    """The median favours the translator with more targets (naga writes three, SPIRV-Cross two): when
    every program of one translator disagrees with every program of the other, no vote says which is
    right, and both fail."""
    img = _images(tmp_path / "in")
    build = _build(tmp_path, "--shader", str(SHADERS / "tonemap.hlsl"), "--entry", "PSMain")
    if plant == "naga_everywhere":     # a naga front-end bug: every naga output has it
        _plant(build / "glsl_es" / "tonemap.es300-naga.frag", "_e49 * 2.51)", "_e49 * 2.5351)")
        for f in ("tonemap.wgsl", "tonemap.wgsl-unroll.wgsl"):
            _plant(build / "wgsl" / f, "2.51f", "2.5351f")
    else:                              # tonemap reaches one SPIRV-Cross target (no ES 1.00): its bug
        _plant(build / "glsl_es" / "tonemap.es300.frag", "_TonemapParams.TexelSize + v_TEXCOORD0)",
               "_TonemapParams.TexelSize + v_TEXCOORD0 + vec2(_TonemapParams.TexelSize.x, 0.0))")
    r = _run("--programs", str(build), *TONEMAP[4:], "--input", f"SceneColor={img['hdr']}", "--out", str(tmp_path / "run"))
    assert r.returncode == 1
    recs = _records(tmp_path / "run")
    assert all(v["status"] == "fail" for v in recs.values()), {k: v["status"] for k, v in recs.items()}
    assert any("disagrees with every" in v["checks"]["differential"].get("reason", "") for v in recs.values())


def test_one_sample_of_sixteen_dropped_fails_lutaos_own_ssao(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    """lutao's own HLSL through the user's path, at a scene's real inputs: the loop ends one sample
    early in one target."""
    sc = tmp_path / "scene"
    assert lutao("scenes", "export", "--out", str(sc), "--scene", "contact", "--resolution", "160x90").returncode == 0
    assert lutao("bake", "-o", str(tmp_path / "lut.png")).returncode == 0
    params = json.loads((sc / "contact_160x90.json").read_text())["shader_params"]
    uniforms = [a for k in ("_SampleRange", "_Area", "_Falloff", "_ProjectionParams") for a in
                ("--uniform", f"{k}={','.join(str(float(v)) for v in np.atleast_1d(params[k]))}")]
    build = _build(tmp_path, "--shader", str(REPO_ROOT / "hlsl_src" / "ssao_lut.hlsl"))
    args = ["--input", f"_CameraDepthNormalsTexture={sc / 'contact_160x90.depthnormals.png'}",
            "--input", f"_SampleTex={tmp_path / 'lut.png'}", "--sampler", "_CameraDepthNormalsTexture=nearest",
            "--sampler", "_SampleTex=nearest,repeat", "--uniform", "_NoiseFactor=10", *uniforms]
    clean = _run("--programs", str(build), *args, "--out", str(tmp_path / "clean"))
    assert clean.returncode == 0, clean.stdout + clean.stderr
    _plant(build / "wgsl" / "ssao_lut.wgsl", "< 16i", "< 15i")
    r = _run("--programs", str(build), *args, "--out", str(tmp_path / "run"))
    assert r.returncode == 1
    recs = _records(tmp_path / "run")
    assert {k for k, v in recs.items() if v["status"] == "fail"} == {"ssao_lut.default.wgsl", "ssao_lut.default.wgsl@webgpu"}


def test_golden_images_by_idiffs_rule(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    img = _images(tmp_path / "in")
    first = _run(*TONEMAP, *REACH, "--input", f"SceneColor={img['hdr']}", "--out", str(tmp_path / "first"))
    assert first.returncode == 0, first.stderr
    exr = _records(tmp_path / "first")["tonemap.default.wgsl"]["images"]["exr"]
    px = oiio.ImageBuf(exr).get_pixels()
    golden, shifted = tmp_path / "golden.png", tmp_path / "shifted.png"
    assert oiio.ImageBuf(np.ascontiguousarray(px)).write(str(golden), "uint8")
    assert oiio.ImageBuf(np.ascontiguousarray(np.roll(px, 1, axis=1))).write(str(shifted), "uint8")  # one texel
    ok = _run(*TONEMAP, *REACH, "--input", f"SceneColor={img['hdr']}", "--expect", str(golden), "--out", str(tmp_path / "ok"))
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert all(r["checks"]["expect"]["verdict"] == "pass" for r in _records(tmp_path / "ok").values())
    bad = _run(*TONEMAP, *REACH, "--input", f"SceneColor={img['hdr']}", "--expect", str(shifted), "--out", str(tmp_path / "bad"))
    assert bad.returncode == 1
    assert all(r["checks"]["expect"]["verdict"] == "fail" for r in _records(tmp_path / "bad").values())
    # idiff's own knobs loosen it, as with idiff -fail/-failpercent.
    loose = _run(*TONEMAP, *REACH, "--input", f"SceneColor={img['hdr']}", "--expect", str(shifted), "--fail", "1",
                 "--hardfail", "1", "--out", str(tmp_path / "loose"))
    assert loose.returncode == 0, loose.stdout


def _entry_point(root: Path, name: str, target: str) -> dict[str, str]:
    """A distribution registering a model under lutao.models, as a user's pyproject would."""
    import os
    dist = root / "mymodels-1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: mymodels\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[lutao.models]\n{name} = {target}\n")
    env = os.environ.copy()
    env["PYTHONPATH"] = os.pathsep.join([str(root), str(REPO_ROOT), env.get("PYTHONPATH", "")])
    return env


def test_a_numpy_model_registered_by_entry_point(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    img = _images(tmp_path / "in")
    env = _entry_point(tmp_path / "site", "aces", "tests.conformance_models:tonemap")
    base = ["matrix", *TONEMAP, *REACH, "--input", f"SceneColor={img['hdr']}"]
    ok = lutao(*base, "--model", "aces", "--out", str(tmp_path / "ok"), env=env)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    recs = _records(tmp_path / "ok")
    assert all(r["checks"]["model"]["verdict"] == "pass" for r in recs.values())
    assert max(r["checks"]["model"]["max"] for r in recs.values()) < 1e-4
    bad = lutao(*base, "--model", "tests.conformance_models:tonemap_bright", "--out", str(tmp_path / "bad"), env=env)
    assert bad.returncode == 1 and all(r["checks"]["model"]["verdict"] == "fail" for r in _records(tmp_path / "bad").values())
    unknown = lutao(*base, "--model", "acse", "--out", str(tmp_path / "u"), env=env)
    assert unknown.returncode == 2 and "aces" in unknown.stderr and "lutao.models" in unknown.stderr


FRAGILE = """Texture2D Src; SamplerState S;
float4 main(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float x = Src.Sample(S, uv).r * 300.0;
    return float4(frac(x), frac(x * 0.5), 0.5, 1.0);   // the fraction of a large number: 2^-3 steps in binary16
}
"""


def test_mediump_policy_draws_binary16_and_catches_a_fragile_shader(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    img = _images(tmp_path / "in")
    safe = _run(*TONEMAP, *REACH, "--precision", "mediump", "--input", f"SceneColor={img['hdr']}", "--out", str(tmp_path / "safe"))
    assert safe.returncode == 0, safe.stdout + safe.stderr
    recs = _records(tmp_path / "safe")
    fp16 = {k for k, r in recs.items() if r["precision"] == "mediump-fp16emu"}
    native = {"tonemap.default.es300.fp16emu", "tonemap.default.es300-naga.fp16emu", "tonemap.default.wgsl.fp16emu"}
    assert fp16 == native | {"tonemap.default.es300.fp16emu@webgl2", "tonemap.default.es300-naga.fp16emu@webgl2",
                             "tonemap.default.wgsl.fp16emu@webgpu"}
    assert all(recs[k]["checks"]["mediump"]["verdict"] == "pass" and recs[k]["checks"]["mediump"]["max"] > 0 for k in fp16)
    (tmp_path / "fragile.hlsl").write_text(FRAGILE)
    bad = _run("--shader", str(tmp_path / "fragile.hlsl"), "--precision", "mediump", "--input", f"Src={img['smooth']}",
               "--out", str(tmp_path / "fragile"))
    assert bad.returncode == 1, bad.stdout
    recs = _records(tmp_path / "fragile")
    # binary16 and llvmpipe's own mediump (SPIRV-Cross writes it; llvmpipe computes it at 16 bits,
    # measured) both fail the mediump bars; naga's programs ignore the policy and pass at highp, and
    # so does SwiftShader's WebGL, which computes mediump at 32 bits.
    prec = {r["precision"] for r in recs.values()}
    assert prec == {"highp", "mediump", "mediump-fp16emu"}
    want = {"highp": "pass", "mediump-fp16emu": "fail"}
    for r in recs.values():
        expected = want.get(r["precision"], "fail" if r["runtime"] == "gl" else "pass")
        assert r["status"] == expected, (r["key"], r["status"], r.get("reason"))


def test_a_package_runs_every_fragment_variant(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    img = _images(tmp_path / "in")
    pkg = tmp_path / "post"
    pkg.mkdir()
    shutil.copy(SHADERS / "bloom.hlsl", pkg)
    (pkg / "lutao.toml").write_text('[package]\nname = "post"\n\n[[shader]]\nname = "bloom"\nsource = "bloom.hlsl"\n'
                                    'entry = "FragUpsample"\nstage = "frag"\n[shader.variants]\ndefault = {}\n'
                                    'hq = { defines = { HIGH_QUALITY = true } }\n')
    args = ["--src", str(pkg), "--input", f"SceneColor={img['ldr']}", "--input", f"BloomLow={img['hdr']}",
            "--uniform", "TexelSize=0.013,0.017,64,48", "--uniform", "Intensity=0.7"]
    r = _run(*args, "--out", str(tmp_path / "run"))
    assert r.returncode == 0, r.stdout + r.stderr
    recs = _records(tmp_path / "run")
    assert {(v["variant"], v["target"]) for v in recs.values()} == {
        (v, t) for v in ("default", "hq") for t in ("es100", "es300", "es300-naga", "wgsl", "wgsl-unroll")}
    one = _run(*args, "--expect", str(img["ldr"]), "--out", str(tmp_path / "x"))
    assert one.returncode == 2 and "bloom.default" in one.stderr and "bloom.hq" in one.stderr


def test_sampling_on_texel_edges_everywhere_is_not_judged(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    """NEAREST half a texel off: every sample on a texel edge, where renderers may round either way;
    the run says it cannot tell right from wrong instead of passing or failing a renderer."""
    img = _images(tmp_path / "in")
    r = _run("--shader", str(SHADERS / "lod_fetch.hlsl"), "--entry", "Main", "--input", f"Source={img['ldr']}",
             "--uniform", f"Offset={0.5 / W!r},{0.5 / H!r}", "--uniform", "Lod=0", "--sampler", "PointClamp=nearest",
             "--out", str(tmp_path / "run"))
    assert r.returncode == 1 and "1/256 pixel" in r.stdout, r.stdout
    recs = _records(tmp_path / "run")
    assert all(v["ambiguous_percent"] > 25 for v in recs.values() if v["status"] != "unsupported")


@pytest.mark.parametrize("case", ["no_input", "unknown_uniform", "bad_image", "not_a_number", "own_flags_alone",
                                  "lutao_programs", "wrong_arity", "yes_define", "wrong_entry", "no_size",
                                  "matrix_arity"])
def test_bad_requests_are_refused_by_name(tmp_path: Path, case: str) -> None:
    img = _images(tmp_path / "in")
    (tmp_path / "junk.png").write_bytes(b"not a png")
    args = {"no_input": [*TONEMAP],
            "unknown_uniform": [*TONEMAP, "--input", f"SceneColor={img['hdr']}", "--uniform", "Exposur=1"],
            "bad_image": [*TONEMAP, "--input", f"SceneColor={tmp_path / 'junk.png'}"],
            "not_a_number": [*TONEMAP[:4], "--uniform", "Exposure=bright", "--input", f"SceneColor={img['hdr']}"],
            "own_flags_alone": ["--quick", "--input", f"SceneColor={img['hdr']}"],
            "lutao_programs": ["--programs", str(REPO_ROOT), "--input", f"SceneColor={img['hdr']}"],
            "wrong_arity": [*TONEMAP[:-2], "--uniform", "TexelSize=0.1", "--input", f"SceneColor={img['hdr']}"],
            "yes_define": [*TONEMAP, "--define", "EXPOSURE_BIAS=yes", "--input", f"SceneColor={img['hdr']}"],
            "wrong_entry": [*TONEMAP[:2], "--entry", "PS_Main", *TONEMAP[4:], "--input", f"SceneColor={img['hdr']}"],
            "no_size": ["--shader", str(_write(tmp_path / "flat.hlsl", FLAT))],
            # A matrix is set row after row, nine values for a float3x3: eight are refused by name.
            "matrix_arity": ["--shader", str(_write(tmp_path / "grade.hlsl", MATRIX)), "--input", f"Src={img['ldr']}",
                             "--uniform", "M=1,0,0,0,1,0,0,0"]}[case]
    r = _run(*args, "--out", str(tmp_path / "run"))
    want = {"no_input": "--input SceneColor=IMAGE", "unknown_uniform": "Exposur", "bad_image": "junk.png",
            "not_a_number": "bright", "own_flags_alone": "--input goes with", "lutao_programs": "--input goes with",
            "wrong_arity": "TexelSize=V,V", "yes_define": "EXPOSURE_BIAS=true", "wrong_entry": "the file has: PSMain",
            "no_size": "--size WxH", "matrix_arity": "row after row"}[case]
    assert r.returncode == 2 and want in r.stderr, r.stderr
    assert not (tmp_path / "run" / "results.json").exists()


FLAT = "float4 main(float4 pos : SV_Position) : SV_Target { return float4(0.25, 0.5, 0.75, 1.0); }\n"
MATRIX = """Texture2D Src; SamplerState S; cbuffer C { float3x3 M; };
float4 main(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target { return float4(mul(M, Src.Sample(S, uv).rgb), 1.0); }
"""


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_texel_loads_by_pixel_position_agree_everywhere(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    """Texture2D.Load at SV_Position: no sampler (SPIRV-Cross's dummy is not asked for as an
    input), and the pixel rows line up on GL and WebGPU alike."""
    img = _images(tmp_path / "in")
    r = _run("--shader", str(SHADERS / "texel_load.hlsl"), "--entry", "CopyPS", "--input", f"Src={img['ldr']}",
             *REACH, "--out", str(tmp_path / "run"))
    assert r.returncode == 0, r.stdout + r.stderr
    recs = _records(tmp_path / "run")
    assert {v["runtime"] for v in recs.values()} >= {"gl", "wgpu", "webgl2", "webgpu"}
    px = oiio.ImageBuf(recs["texel_load.default.wgsl"]["images"]["exr"]).get_pixels()
    src = oiio.ImageBuf(str(img["ldr"])).get_pixels()
    # Pixel (x, y) from the top is the mean of the input's (x, y) and its neighbour one texel up-left
    # in the rows as uploaded (bottom first): the shader reads the file's rows in the file's order.
    bottom = src[::-1]
    want = (bottom[5, 5] + bottom[4, 4]) / 2
    assert np.allclose(px[::-1][5, 5], want, atol=1 / 255)


def test_idiff_rule_and_spread_on_known_images() -> None:
    """judge.py on images whose answer is known: idiff's fail/failpercent/hardfail/warn, NaN as a
    failing pixel, the spread as slack, and a lone disagreement in three targets found."""
    from harness.conformance import judge
    b = judge.Bars(fail=0.01, failpercent=1.0, hardfail=0.5, warn=0.001, warnpercent=0.0)
    ref = np.zeros((10, 10, 4))
    one = ref.copy()
    one[3, 4, 0] = 0.2                    # 1% of pixels over fail: not more than failpercent
    assert judge.idiff(one, ref, b)["verdict"] == "warn"
    two = one.copy()
    two[5, 5, 2] = 0.2                    # 2%: fails
    assert judge.idiff(two, ref, b)["verdict"] == "fail"
    hard = ref.copy()
    hard[0, 0, 3] = 0.6                   # one pixel over hardfail fails alone
    assert judge.idiff(hard, ref, b)["verdict"] == "fail"
    nan = ref.copy()
    nan[9, 9, 1] = np.nan
    assert judge.idiff(nan, ref, b)["verdict"] == "fail" and judge.idiff(nan, nan, b)["verdict"] != "fail"
    # The worst pixel is reported top row first, as the files show it.
    assert judge.idiff(hard, ref, b)["worst_pixel"] == [0, 9]
    # Slack: a pixel that moves 0.6 under the shift may differ by 0.6.
    moved = ref.copy()
    moved[0, 0, 3] = 0.6
    assert judge.spread(ref, [moved, ref])[0, 0] == pytest.approx(0.6)
    assert judge.idiff(hard, ref, b, judge.spread(ref, [moved, ref]))["verdict"] == "pass"
    d = judge.differential({"a": ref, "b": ref, "c": two}, b)
    assert [d[k]["verdict"] for k in "abc"] == ["pass", "pass", "fail"]
    d2 = judge.differential({"a": ref, "c": two}, b)
    assert d2["a"]["verdict"] == d2["c"]["verdict"] == "fail"
    assert judge.differential({"a": ref}, b)["a"]["verdict"] == "unjudged"
    # A NaN in one of three: that one fails, the median stays finite, and no slack excuses it.
    d3 = judge.differential({"a": ref, "b": ref, "c": nan}, b, judge.spread(nan, [ref, nan]))
    assert [d3[k]["verdict"] for k in "abc"] == ["pass", "pass", "fail"]


def test_a_malformed_thresholds_file_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from harness.conformance import judge
    from harness.errors import LutaoError
    bad = tmp_path / "thresholds.toml"
    bad.write_text(judge.THRESHOLDS.read_text().replace("failpercent = 0.01", "failpercnt = 0.01", 1))
    monkeypatch.setattr(judge, "THRESHOLDS", bad)
    judge.bars.cache_clear()
    try:
        with pytest.raises(LutaoError, match=r"failpercnt|failpercent"):
            judge.bars("differential")
    finally:
        judge.bars.cache_clear()


def test_a_second_run_into_the_same_folder_is_refused_and_sums_up(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    img = _images(tmp_path / "in")
    args = [*TONEMAP, *REACH, "--input", f"SceneColor={img['hdr']}", "--runtime", "gl", "--runtime", "wgpu",
            "--out", str(tmp_path / "run")]
    first = _run(*args)
    assert first.returncode == 0 and "conformance: 4 programs: pass 4" in first.stdout, first.stdout
    again = _run(*args)
    assert again.returncode == 2 and "--force" in again.stderr
    assert _run(*args, "--force").returncode == 0


def test_nagas_unnamed_sampler_takes_the_one_declared(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    """Without a SPIRV-Cross target nothing names the sampler of naga's GLSL; the shader declares
    one, so --sampler reaches it: NEAREST on both, where LINEAR on one would differ (noise input)."""
    img = _images(tmp_path / "in")
    r = _run("--shader", str(SHADERS / "lod_fetch.hlsl"), "--entry", "Main", "--target", "es300-naga", "--target", "wgsl",
             "--input", f"Source={img['ldr']}", "--uniform", "Offset=0.013,0.021", "--uniform", "Lod=0",
             "--sampler", "PointClamp=nearest", "--runtime", "gl", "--runtime", "wgpu", "--out", str(tmp_path / "run"))
    assert r.returncode == 0, r.stdout
    assert {v["status"] for v in _records(tmp_path / "run").values()} == {"pass"}


def test_a_golden_image_catches_a_third_of_a_percent_constant_in_one_of_two_targets(gl_ok: None, wgpu_ok: None,
                                                                            tmp_path: Path) -> None:
    """The plant a new user tried, smaller: one of ACES's constants 0.3% off in wgsl, es300 beside it.
    Two targets cannot say which one is wrong; the golden image does: it fails wgsl (every pixel
    shifted, each within the per-pixel bars: the mean-difference bar) and passes es300, whose
    differential steps aside."""
    img = _images(tmp_path / "in")
    two = ["--target", "es300", "--target", "wgsl", "--runtime", "gl", "--runtime", "wgpu"]
    build = _build(tmp_path, "--shader", str(SHADERS / "tonemap.hlsl"), "--entry", "PSMain", *two[:4])
    args = [*TONEMAP[4:], "--input", f"SceneColor={img['hdr']}", *two[4:]]
    clean = _run("--programs", str(build), *args, "--out", str(tmp_path / "clean"))
    assert clean.returncode == 0, clean.stdout + clean.stderr
    px = oiio.ImageBuf(_records(tmp_path / "clean")["tonemap.default.es300"]["images"]["exr"]).get_pixels()
    golden = tmp_path / "golden.png"
    assert oiio.ImageBuf(np.ascontiguousarray(px)).write(str(golden), "uint8")
    ok = _run("--programs", str(build), *args, "--expect", str(golden), "--out", str(tmp_path / "ok"))
    assert ok.returncode == 0, ok.stdout
    clean_bias = max(abs(r["checks"]["expect"]["bias"]) for r in _records(tmp_path / "ok").values())
    # A third of a percent: every pixel within the per-pixel bars, caught by the mean-difference bar.
    _plant(build / "wgsl" / "tonemap.wgsl", "2.51f", "2.51753f")
    r = _run("--programs", str(build), *args, "--expect", str(golden), "--out", str(tmp_path / "run"))
    recs = _records(tmp_path / "run")
    assert r.returncode == 1, r.stdout
    wgsl = recs["tonemap.default.wgsl"]
    assert wgsl["status"] == "fail" and "every pixel is shifted" in wgsl["reason"], wgsl.get("reason")
    assert wgsl["checks"]["expect"]["max"] < 0.006 and recs["tonemap.default.es300"]["status"] == "pass"
    planted_bias = abs(wgsl["checks"]["expect"]["bias"])
    assert clean_bias < 1e-4 and planted_bias > 1e-3, (clean_bias, planted_bias)    # the bar, 5e-4, between
