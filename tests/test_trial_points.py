"""Small points a new user's trial of `lutao build --shader` / `lutao matrix --shader` found (issue
30): a wrong entry point is bad input (exit 2) naming what the file has; an --input for a texture no
program has is named as unknown with the textures there are; every wrong --uniform is said in one
message; every GLSL ES 1.00 refusal names the same targets to build instead; a program that writes
SV_Depth draws through the bundles' WebGPU module (a depth attachment from the contract)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from harness import languages, targets
from harness.errors import LutaoError
from harness.toolchain import front

from .conftest import lutao

GRADE = """Texture2D Src : register(t0);
SamplerState SrcSampler : register(s0);
cbuffer Grade { float Exposure; float3 Tint; float2 Offset; int Steps; };
float4 PSMain(float2 uv : TEXCOORD0) : SV_Target
{
    float3 c = Src.Sample(SrcSampler, uv + Offset).rgb;
    return float4(c * Exposure * Tint * Steps, 1.0);
}
float4 BlitPS(float2 uv : TEXCOORD0) : SV_Target { return Src.Sample(SrcSampler, uv); }
"""
# SV_Depth from a texture: WebGPU makes a pipeline of it only with a depth attachment.
DEPTH = """Texture2D Src : register(t0);
SamplerState SrcSampler : register(s0);
float4 PSMain(float2 uv : TEXCOORD0, out float depth : SV_Depth) : SV_Target
{
    float4 c = Src.Sample(SrcSampler, uv);
    depth = c.g * 0.5 + 0.25;
    return float4(c.rgb, 1.0);
}
"""


def _files(tmp_path: Path, source: str = GRADE) -> tuple[Path, Path]:
    f = tmp_path / "grade.hlsl"
    f.write_text(source)
    y, x = np.mgrid[0:24, 0:32]
    img = np.stack([x / 32, y / 24, 0.25 + 0.5 * ((x + y) % 3) / 2, np.ones_like(x, dtype=float)], -1)
    png = tmp_path / "src.png"
    assert oiio.ImageBuf(img.astype(np.float32)).write(str(png), "uint8")
    return f, png


@pytest.mark.parametrize("command", ["build", "matrix"])
def test_a_wrong_entry_point_is_bad_input_naming_the_file_and_its_entry_points(tmp_path: Path, command: str) -> None:
    f, png = _files(tmp_path)
    extra = ["--input", f"Src={png}"] if command == "matrix" else []
    res = lutao(command, "--shader", str(f), "--entry", "PSMian", *extra, "--out", str(tmp_path / "o"))
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr, res.stderr
    assert str(f) in res.stderr and "'PSMian'" in res.stderr and "the file has: PSMain, BlitPS" in res.stderr
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").rglob("*.frag"))


@pytest.mark.parametrize("command", ["build", "matrix"])
def test_a_packages_wrong_entry_point_is_bad_input_naming_its_lutao_toml(tmp_path: Path, command: str) -> None:
    src = tmp_path / "pkg"
    src.mkdir()
    (src / "grade.hlsl").write_text(GRADE)
    (src / "lutao.toml").write_text('[package]\nname = "p"\n[[shader]]\nname = "grade"\nsource = "grade.hlsl"\n'
                                    'entry = "PSMian"\nstage = "frag"\n')
    res = lutao(command, "--src", str(src), "--out", str(tmp_path / "o"))
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr and str(src / "lutao.toml") in res.stderr, res.stderr
    assert str(src / "grade.hlsl") in res.stderr and "'PSMian'" in res.stderr, res.stderr
    assert "the file has: PSMain, BlitPS" in res.stderr and "`entry` of shader grade" in res.stderr, res.stderr


def test_an_entry_point_in_an_included_header_or_a_macro_is_left_to_glslang(tmp_path: Path) -> None:
    (tmp_path / "common.hlsl").write_text("float4 PSMain(float2 uv : TEXCOORD0) : SV_Target { return uv.xyxy; }\n")
    f = tmp_path / "main.hlsl"
    f.write_text('#include "common.hlsl"\n')
    front.check_entry(f, "PSMain")                       # in the header: no refusal
    with pytest.raises(LutaoError, match=r"has no entry point 'main' \(the file has: PSMain\)"):
        front.check_entry(f, "main")
    (tmp_path / "lost.hlsl").write_text('#include "missing.hlsl"\n')
    front.check_entry(tmp_path / "lost.hlsl", "main")    # glslang names the missing header itself


def test_an_input_for_a_texture_no_program_has_is_named_with_the_ones_they_have(tmp_path: Path) -> None:
    f, png = _files(tmp_path)
    res = lutao("matrix", "--shader", str(f), "--entry", "BlitPS", "--target", "es300", "--input", f"Scene={png}",
                "--out", str(tmp_path / "o"))
    assert res.returncode == 2, res.stderr
    assert "--input Scene: no program has a texture of that name (their textures: Src)" in res.stderr, res.stderr


def test_every_wrong_uniform_value_is_said_in_one_message(tmp_path: Path) -> None:
    f, png = _files(tmp_path)
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--target", "es300", "--target", "wgsl",
                "--input", f"Src={png}", "--uniform", "Exposure=1,2", "--uniform", "Tint=1,1",
                "--uniform", "Offset=0,0", "--uniform", "Steps=1.5", "--out", str(tmp_path / "o"))
    assert res.returncode == 2, res.stderr
    assert "3 uniforms are given wrong values" in res.stderr, res.stderr
    for says in ("Exposure: 2 value(s)", "give Exposure=V", "Tint: 2 value(s)", "give Tint=V,V,V",
                 "Steps=1.5", "give whole numbers"):
        assert says in res.stderr, res.stderr
    assert "Offset" not in res.stderr and res.stderr.count("--uniform Tint") == 1, res.stderr


ES100_REFUSED = {
    "texel fetch": ("has no texel fetch", "Texture2D T;\n"
                    "float4 main(float4 p : SV_Position) : SV_Target { return T.Load(int3(p.xy, 0)); }"),
    "volume": ("has no Texture3D", "Texture3D V; SamplerState S;\n"
               "float4 main(float2 uv : TEXCOORD0) : SV_Target { return V.Sample(S, uv.xyx); }"),
    "uint": ("has no unsigned integers", "cbuffer C { uint Frame; };\n"
             "float4 main(float2 uv : TEXCOORD0) : SV_Target { return float4((Frame & 7u) / 7.0, uv, 1); }"),
    "loop": ("has no loops whose trip count", "Texture2D T; SamplerState S; cbuffer C { float Taps; };\n"
             "float4 main(float2 uv : TEXCOORD0) : SV_Target { float s = 0; for (float i = 0; i < Taps; i++) "
             "s += T.Sample(S, uv + i * 0.01).r; return s.xxxx; }"),
}


@pytest.mark.parametrize("case", sorted(ES100_REFUSED))
def test_every_es100_refusal_names_the_same_targets_to_build_instead(tmp_path: Path, case: str) -> None:
    f = tmp_path / "s.hlsl"
    refusal, source = ES100_REFUSED[case]
    f.write_text(source + "\n")
    res = lutao("build", "--shader", str(f), "--target", "es100", "--out", str(tmp_path / "o"), "--keep-going")
    assert res.returncode == 4 and refusal in res.stderr, res.stderr
    # Every target whose language is not GLSL ES 1.00, by its name in the registry, in one phrase.
    others = [t.name for t in targets.TARGETS.values() if t.language != "es100"]
    assert f"{languages.build_instead(others)}" in res.stderr, res.stderr
    assert "es300 and wgsl" not in res.stderr and "for the wgsl targets" not in res.stderr, res.stderr


def test_the_phrase_is_built_from_target_names() -> None:
    assert languages.build_instead([]).startswith("no target lutao writes can take it")
    names = languages.targets_where(lambda lang: lang.name != "es100")
    assert names and set(names) <= set(targets.TARGETS)
    assert languages.build_instead(names, "rewrite it").endswith(", or rewrite it")


def test_a_program_that_writes_depth_draws_through_the_bundles_webgpu_module(browser_ok: None, gl_ok: None,
                                                                             wgpu_ok: None, tmp_path: Path) -> None:
    f, png = _files(tmp_path, DEPTH)
    out = tmp_path / "run"
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--target", "es300", "--target", "wgsl",
                "--runtime", "gl", "--runtime", "wgpu", "--runtime", "webgpu", "--input", f"Src={png}",
                "--out", str(out))
    recs = {r["key"]: r for r in json.loads((out / "results.json").read_text())["records"]}
    assert recs["grade.default.wgsl@webgpu"]["status"] == "pass", recs["grade.default.wgsl@webgpu"]
    assert res.returncode == 0 and all(r["status"] == "pass" for r in recs.values()), res.stdout + res.stderr
    # From the manifest, not from reading the program: the stage says it writes depth.
    man = json.loads((out / "build" / "wgsl" / "manifest.json").read_text())
    assert man["stages"]["grade.wgsl"]["writes_depth"] is True


DDX = """Texture2D Src : register(t0);
SamplerState SrcSampler : register(s0);
cbuffer P { float Gain; };
float4 PSMain(float2 uv : TEXCOORD0) : SV_Target
{
    float3 c = Src.Sample(SrcSampler, uv).rgb;
    return float4(abs(ddx(c)) * 4.0 + c * Gain, 1.0);
}
"""


def _smooth(tmp_path: Path, source: str) -> tuple[Path, Path]:
    f = tmp_path / "grade.hlsl"
    f.write_text(source)
    y, x = np.mgrid[0:24, 0:32]
    img = np.stack([(x / 32) ** 2, y / 24, 0.5 + 0.25 * np.sin(x / 5.0), np.ones_like(x, dtype=float)], -1)
    png = tmp_path / "src.png"
    assert oiio.ImageBuf(img.astype(np.float32)).write(str(png), "uint8")
    return f, png


def test_webgl1_enables_the_extensions_a_program_needs_before_compiling(browser_ok: None, gl_ok: None,
                                                                        tmp_path: Path) -> None:
    f, png = _smooth(tmp_path, DDX)
    out = tmp_path / "run"
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--target", "es100", "--target", "es300",
                "--runtime", "gl", "--runtime", "webgl1", "--input", f"Src={png}", "--uniform", "Gain=0.5",
                "--out", str(out))
    recs = {r["key"]: r for r in json.loads((out / "results.json").read_text())["records"]}
    row = recs["grade.default.es100@webgl1"]
    # Drawn and judged (OES_standard_derivatives enabled by getExtension), not `unsupported`.
    assert row["status"] in ("pass", "warn") and "size" in row, row
    assert res.returncode == 0, res.stdout + res.stderr


MRT = """Texture2D Src : register(t0);
SamplerState SrcSampler : register(s0);
struct Out { float4 albedo : SV_Target0; float4 normal : SV_Target1; };
Out PSMain(float2 uv : TEXCOORD0)
{
    Out o;
    o.albedo = Src.Sample(SrcSampler, uv);
    o.normal = float4(uv, BUG, 1.0);
    return o;
}
"""


def test_every_colour_output_is_drawn_and_judged_on_gl_and_wgpu_a_planted_bug_fails(gl_ok: None, wgpu_ok: None,
                                                                                     tmp_path: Path) -> None:
    f, png = _smooth(tmp_path, MRT.replace("BUG", "0.5"))
    out = tmp_path / "run"
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--target", "es300", "--target", "es300-naga",
                "--target", "wgsl", "--target", "wgsl-unroll", "--runtime", "gl", "--runtime", "wgpu",
                "--input", f"Src={png}", "--out", str(out))
    recs = {r["key"]: r for r in json.loads((out / "results.json").read_text())["records"]}
    assert res.returncode == 0 and all(r["status"] == "pass" and "note" not in r for r in recs.values()), res.stdout
    assert recs["grade.default:SV_Target1.es300"]["output"] == "SV_Target1" and len(recs) == 8, sorted(recs)
    # A bug planted in SV_Target1 of one target (a build edited by hand) fails that row, and the run.
    prog = out / "build" / "glsl_es" / "grade.es300.frag"
    text = prog.read_text()
    assert text.count("0.5, 1.0)") == 1, text
    prog.write_text(text.replace("0.5, 1.0)", "0.55, 1.0)"))
    res = lutao("matrix", "--programs", str(out / "build"), "--runtime", "gl", "--runtime", "wgpu",
                "--input", f"Src={png}", "--out", str(tmp_path / "bug"))
    recs = {r["key"]: r for r in json.loads((tmp_path / "bug" / "results.json").read_text())["records"]}
    assert res.returncode == 1 and recs["grade.default:SV_Target1.es300"]["status"] == "fail", res.stdout
    assert recs["grade.default.es300"]["status"] == "pass", res.stdout


def test_a_bug_in_every_naga_sv_target1_fails_with_a_golden_for_sv_target0(gl_ok: None, wgpu_ok: None,
                                                                          tmp_path: Path) -> None:
    """The second trial: an --expect for SV_Target0 dropped the translator-wide rule for SV_Target1,
    so one bug in all three naga programs passed them and failed SPIRV-Cross's right es300."""
    from harness.conformance.inputs import read_image
    f, png = _smooth(tmp_path, MRT.replace("BUG", "0.5"))
    out, args = tmp_path / "run", ["--runtime", "gl", "--runtime", "wgpu", "--input", f"Src={png}"]
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--target", "es300", "--target", "es300-naga",
                "--target", "wgsl", "--target", "wgsl-unroll", *args, "--out", str(out))
    assert res.returncode == 0, res.stdout + res.stderr
    golden = tmp_path / "albedo.exr"
    rec = next(r for r in json.loads((out / "results.json").read_text())["records"] if r["key"] == "grade.default.es300")
    assert oiio.ImageBuf(read_image(Path(rec["images"]["exr"]))[0][::-1].astype(np.float32)).write(str(golden))
    for prog in [*(out / "build" / "glsl_es").glob("*es300-naga.frag"), *(out / "build" / "wgsl").glob("*.wgsl")]:
        text = prog.read_text()
        assert text.count("0.5f, 1f)") + text.count("0.5, 1.0)") == 1, prog
        prog.write_text(text.replace("0.5f, 1f)", "0.55f, 1f)").replace("0.5, 1.0)", "0.55, 1.0)"))
    res = lutao("matrix", "--programs", str(out / "build"), *args, "--expect", str(golden), "--out", str(tmp_path / "bug"))
    recs = {r["key"]: r for r in json.loads((tmp_path / "bug" / "results.json").read_text())["records"]}
    assert res.returncode == 1, res.stdout
    for t in ("es300-naga", "wgsl", "wgsl-unroll"):
        assert recs[f"grade.default:SV_Target1.{t}"]["status"] == "fail", (t, res.stdout)
        assert recs[f"grade.default.{t}"]["status"] == "pass", (t, res.stdout)


@pytest.mark.parametrize("case", ["mrt", "depth"])
def test_an_output_the_run_does_not_judge_is_said_in_the_row_never_a_silent_pass(browser_ok: None, gl_ok: None,
                                                                                 tmp_path: Path, case: str) -> None:
    f, png = _smooth(tmp_path, MRT.replace("BUG", "0.5") if case == "mrt" else DEPTH)
    out = tmp_path / "run"
    # The browser runtimes draw SV_Target0 only; no runtime here reads depth back.
    runtime = "webgl2" if case == "mrt" else "gl"
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--target", "es300", "--target", "es300-naga",
                "--runtime", runtime, "--input", f"Src={png}", "--out", str(out))
    recs = json.loads((out / "results.json").read_text())["records"]
    what = "SV_Target1" if case == "mrt" else "SV_Depth"
    assert recs and all(r["status"] == "pass" and what in " ".join(r["not_judged"]) for r in recs), recs
    assert all(what in r["note"] and "not judged" in r["note"] for r in recs), recs
    assert res.stdout.count("(note: not judged: ") == len(recs), res.stdout
    assert "not judged" in (out / "junit.xml").read_text()


# naga's error as it writes it into a pipe: coloured, the cause on the line after the tool's own.
NAGA = ("/b/wgsl/post.wgsl (naga validator): naga failed (exit 255):\n"
        "\x1b[0m\x1b[1m\x1b[38;5;9merror\x1b[0m\x1b[1m: Global variable [2] '_Params' is invalid\x1b[0m\n"
        "   \x1b[0m\x1b[36m=\x1b[0m The array stride 8 is not a multiple of the required alignment 16\n")


def test_a_tools_error_is_stored_without_ansi_escapes_and_summed_up_by_its_cause(tmp_path: Path, monkeypatch) -> None:
    from harness import tools
    from harness.errors import CompileError
    from harness.toolchain import proc, write
    assert write.summary(NAGA) == ("/b/wgsl/post.wgsl (naga validator): naga failed (exit 255): error: Global "
                                   "variable [2] '_Params' is invalid")
    fake = tmp_path / "naga"
    fake.write_text("#!/bin/sh\nprintf '\\033[1m\\033[38;5;9merror\\033[0m: bad\\n' >&2\nexit 255\n")
    fake.chmod(0o755)
    monkeypatch.setattr(tools, "require", lambda name: str(fake))
    with pytest.raises(CompileError) as e:
        proc.run("naga", [], what="x.wgsl (naga validator)")
    assert "\x1b" not in str(e.value) and str(e.value).endswith("naga failed (exit 255):\nerror: bad"), repr(str(e.value))


def test_a_not_built_row_points_to_its_error_file(tmp_path: Path) -> None:
    f, png = _smooth(tmp_path, GRADE.replace("int Steps", "uint Steps"))
    out = tmp_path / "run"
    lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--target", "es100", "--target", "es300",
          "--runtime", "gl", "--input", f"Src={png}", "--uniform", "Exposure=1", "--uniform", "Tint=1,1,1",
          "--uniform", "Offset=0,0", "--uniform", "Steps=1", "--out", str(out))
    row = next(r for r in json.loads((out / "results.json").read_text())["records"] if r["target"] == "es100")
    err = out / "build" / "glsl_es" / "grade.es100.frag.error.txt"
    assert row["status"] == "not_built" and f"(the whole error: {err})" in row["reason"], row
    assert err.is_file() and str(err) in (out / "junit.xml").read_text()


TWO_CBUFFERS = """Texture2D Src : register(t0);
SamplerState SrcSampler : register(s0);
cbuffer PerFrame { float4 Time; };
cbuffer PerMaterial { float4 Color; };
float4 PSMain(float2 uv : TEXCOORD0) : SV_Target { return Src.Sample(SrcSampler, uv + Time.y * 0.01) * Color; }
"""


def test_two_cbuffers_draw_where_the_target_sets_them_one_by_one_and_say_what_judged_them(
        gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    f, png = _smooth(tmp_path, TWO_CBUFFERS)
    out = tmp_path / "run"
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--runtime", "gl", "--runtime", "wgpu",
                "--input", f"Src={png}", "--uniform", "Time=0,1,0,0", "--uniform", "Color=1,0.5,0.25,1",
                "--out", str(out))
    recs = {r["target"]: r for r in json.loads((out / "results.json").read_text())["records"]}
    for t in ("es300-naga", "wgsl", "wgsl-unroll"):
        assert recs[t]["status"] == "unsupported" and "one cbuffer" in recs[t]["reason"], recs[t]
    for t in ("es100", "es300"):
        # SPIRV-Cross's GLSL sets each cbuffer member by member: drawn, and judged by SPIRV-Cross alone.
        assert recs[t]["status"] in ("pass", "warn") and "spirv-cross" in recs[t]["note"], recs[t]
        assert "--expect or --model" in recs[t]["note"] and "(note: judged only against" in res.stdout


def _readme_section() -> str:
    text = (Path(__file__).parents[1] / "README.md").read_text()
    return " ".join(text.split("## Your own shaders: the conformance run", 1)[1].split("\n## ", 1)[0].split())


@pytest.mark.parametrize("kind", ["Texture2D", "TextureCube"])
def test_the_readmes_uv_of_an_input_image_and_default_sampler_are_what_is_drawn(gl_ok: None, tmp_path: Path,
                                                                                kind: str) -> None:
    img = np.zeros((16, 16, 4), np.float32)
    img[..., 3] = 1
    img[:8, :, 0] = 1     # the file's top rows red, its bottom rows blue
    img[8:, :, 2] = 1
    png = tmp_path / "tb.png"
    assert oiio.ImageBuf(img).write(str(png), "uint8")
    # v = 0.1 (2D) and v = 1.1 (clamped: the top row); +X at y = 0.9 is t = 0.05 of the +X face.
    at = {"Texture2D": "Src.Sample(S, float2(0.5, 0.1)) + Src.Sample(S, float2(0.5, 1.1)) * 0.5",
          "TextureCube": "Src.Sample(S, float3(1.0, 0.9, 0.0))"}[kind]
    f = tmp_path / "uv.hlsl"
    f.write_text(f"{kind} Src; SamplerState S;\nfloat4 PSMain(float2 uv : TEXCOORD0) : SV_Target "
                 f"{{ return float4(({at}).rgb, 1.0); }}\n")
    out = tmp_path / "run"
    lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--target", "es300", "--runtime", "gl", "--size", "4x4",
          "--input", f"Src={','.join([str(png)] * (6 if kind == 'TextureCube' else 1))}", "--out", str(out))
    got = oiio.ImageBuf(str(out / "images" / "uv.default.es300.exr")).get_pixels()[0, 0, :3]
    readme = _readme_section()
    if kind == "Texture2D":
        assert np.allclose(got, [0.5, 0, 1], atol=0.02), got
        assert "each with the file's bottom row at v = 0 and its top row at v = 1" in readme
        assert "Every sampler is `linear,clamp` unless `--sampler NAME=linear|nearest[,clamp|repeat]`" in readme
    else:
        assert np.allclose(got, [1, 0, 0], atol=0.02), got
        assert "each file's top row at t = 0" in readme
    assert "`wgsl-unroll`: naga's WGSL" in readme and "with row 0 at the bottom (v = 0)" in readme


def test_a_bool_in_a_cbuffer_on_es100_is_refused_as_a_bool_not_a_uint(tmp_path: Path) -> None:
    f, _ = _smooth(tmp_path, GRADE.replace("int Steps", "bool Invert").replace("* Steps", "* (Invert ? -1.0 : 1.0)"))
    res = lutao("build", "--shader", str(f), "--entry", "PSMain", "--target", "es100", "--out", str(tmp_path / "o"))
    assert res.returncode == 4 and "has no bools in a cbuffer (a `bool` in a cbuffer" in res.stderr, res.stderr
    assert "uint` values" not in res.stderr and "declare it an int or a float" in res.stderr, res.stderr
    # A real uint is still said as one.
    f.write_text(GRADE.replace("int Steps", "uint Steps"))
    res = lutao("build", "--shader", str(f), "--entry", "PSMain", "--target", "es100", "--out", str(tmp_path / "o"))
    assert res.returncode == 4 and "has no unsigned integers" in res.stderr, res.stderr


def test_the_messages_for_a_missing_matrix_and_a_texture2d_of_two_images_say_what_to_give(tmp_path: Path) -> None:
    src = GRADE.replace("cbuffer Grade {", "cbuffer Grade { float4x4 World; float4 W[3];").replace(
        "return float4(", "return mul(World, W[2]) + float4(")
    f, png = _smooth(tmp_path, src)
    base = ["matrix", "--shader", str(f), "--entry", "PSMain", "--target", "es300", "--runtime", "gl",
            "--out", str(tmp_path / "o")]
    res = lutao(*base, "--input", f"Src={png}", "--uniform", "Exposure=1", "--uniform", "Tint=1,1,1",
                "--uniform", "Offset=0,0", "--uniform", "Steps=1")
    assert res.returncode == 2, res.stderr
    assert "--uniform World=V,...(16 values, row after row)" in res.stderr, res.stderr
    assert "--uniform W=V,...(12 values, element by element)" in res.stderr, res.stderr
    res = lutao(*base, "--input", f"Src={png},{png}", "--uniform", "Exposure=1", "--uniform", "Tint=1,1,1",
                "--uniform", "Offset=0,0", "--uniform", "Steps=1", "--uniform", f"World={','.join(['1'] * 16)}",
                "--uniform", f"W={','.join(['1'] * 12)}")
    assert res.returncode == 2 and res.stderr.rstrip().endswith("is a Texture2D: give one image"), res.stderr


def test_an_image_constant_as_its_user_sees_it_is_degenerate() -> None:
    """The second trial: an edge detect of a linear ramp gave half-float rounding alone (3.5e-4)
    and passed the exact-constant test. Under an 8-bit step on every channel it is constant."""
    from harness.conformance import judge
    rng = np.random.default_rng(3)
    near = (0.5 + rng.uniform(-1.75e-4, 1.75e-4, (16, 16, 4))).astype(np.float32)
    said = judge.degenerate(near, None, [])
    assert said is not None and said["verdict"] == "fail" and "within an 8-bit step" in said["reason"], said
    varies = near.copy()
    varies[0, 0, 1] += 2.0 / 255.0                         # one channel of one pixel moves two steps
    assert judge.degenerate(varies, None, []) is None
    assert "every pixel is (0.5" in judge.degenerate(np.full((4, 4, 4), 0.5, np.float32), None, [])["reason"]
