"""A conformance run that never passes what it cannot judge (issue 30): every texture kind refused
in lutao's words where a target lacks it and never drawn with a 2D stand-in, a constant image or one
that does not change with its textures black flagged, and every target that did not build a row of
the run that fails it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from harness import languages
from harness.stages import artifacts

from .conftest import lutao

ENV = """TextureCube Sky;
Texture2DArray Layers;
SamplerState LinearClamp;
cbuffer P { float Mix; float Layer; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float3 dir = normalize(float3(uv * 2.0 - 1.0, 1.0));
    return float4(lerp(Sky.Sample(LinearClamp, dir).rgb, Layers.Sample(LinearClamp, float3(uv, Layer)).rgb, Mix), 1.0);
}
"""
GRADE3D = """Texture2D Source;
Texture3D Lut;
SamplerState LinearClamp;
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    min16float3 c = (min16float3)Source.Sample(LinearClamp, uv).rgb;
    return float4(Lut.Sample(LinearClamp, (float3)c * 0.9375 + 0.03125).rgb, 1.0);
}
"""
FLAT = """cbuffer P { float Gain; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target { return float4(Gain, 0.25, 0.5, 1.0); }
"""
# Reads its texture, but at these inputs (colours <= 1) its output never depends on it.
BLIND = """Texture2D Source;
SamplerState LinearClamp;
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float4 c = Source.Sample(LinearClamp, uv);
    return float4(uv, step(2.0, c.r + c.g), 1.0);
}
"""
UINT = """cbuffer P { uint Steps; float Gain; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return float4(uv * Gain * (float)(Steps & 3u), 0.5, 1.0);
}
"""


def _file(tmp: Path, name: str, text: str) -> Path:
    (tmp / name).write_text(text)
    return tmp / name


def _image(tmp: Path) -> Path:
    rng = np.random.default_rng(11)
    return artifacts.save_png(tmp / "img.png", rng.random((24, 24, 3)).astype(np.float32))


def _records(out: Path) -> dict[str, dict]:
    return {r["key"]: r for r in json.loads((out / "results.json").read_text())["records"]}


@pytest.mark.parametrize(("source", "says"), [(ENV, "has no Texture2DArray (Layers is one)"),
                                              (GRADE3D, "has no Texture3D (Lut is one)")])
def test_es100_refuses_a_texture_kind_in_lutaos_words_and_the_rest_build(tmp_path: Path, source: str,
                                                                         says: str) -> None:
    f = _file(tmp_path, "s.hlsl", source)
    res = lutao("build", "--shader", str(f), "--entry", "PSMain", "--out", str(tmp_path / "b"), "--keep-going")
    assert res.returncode == 4, res.stderr
    assert f"es100 failed: {f} (PSMain, default, es100): GLSL ES 1.00 (GLES2, WebGL 1) {says}" in res.stderr
    assert "Reserved word" not in res.stderr and "syntax error" not in res.stderr
    assert "built s.hlsl (PSMain, frag) for es300, es300-naga, wgsl, wgsl-unroll" in res.stdout


def test_the_language_records_know_their_texture_kinds() -> None:
    assert "Texture3D" not in languages.get("es100").textures and "TextureCube" in languages.get("es100").textures
    assert {"Texture3D", "Texture2DArray"} <= languages.get("es300").textures
    assert "TextureCubeArray" in languages.get("wgsl").textures - languages.get("es300").textures
    with pytest.raises(Exception, match="no backend for language 'msl'"):
        languages.get("msl")


def test_a_cube_given_a_2d_image_is_refused_by_name_and_drawn_when_given_its_faces(tmp_path: Path, gl_ok: None,
                                                                                   wgpu_ok: None) -> None:
    """Never drawn with a 2D image in a cube's place (an unbound cube samples black on every target
    alike: a false pass). Given its six faces and the array's layers, it is drawn and judged where the
    target has both kinds (tests/test_texture_kinds.py checks each kind against a NumPy golden)."""
    f, img = _file(tmp_path, "env.hlsl", ENV), _image(tmp_path)
    out = tmp_path / "c"
    common = ["matrix", "--shader", str(f), "--entry", "PSMain", "--uniform", "Mix=0.5", "--uniform", "Layer=0",
              "--runtime", "gl", "--runtime", "wgpu"]
    res = lutao(*common, "--out", str(out), "--input", f"Sky={img}", "--input", f"Layers={img}")
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert "--input Sky: 1 image(s), but Sky is a TextureCube: give six images" in res.stderr
    assert not (out / "results.json").exists()
    res = lutao(*common, "--out", str(tmp_path / "d"), "--input", "Sky=" + ",".join([str(img)] * 6),
                "--input", f"Layers={img}")
    recs = _records(tmp_path / "d")
    assert recs["env.default.es100"]["status"] == "not_built" and "has no Texture2DArray" in recs["env.default.es100"]["reason"]
    drawn = [r for k, r in recs.items() if k != "env.default.es100"]
    assert len(drawn) == 4 and all(r["status"] == "pass" for r in drawn), drawn
    assert res.returncode == 1, res.stderr        # the unbuilt es100 row fails the run unless --target excuses it


def test_a_constant_image_fails_everywhere_unless_a_golden_image_judges_it(tmp_path: Path, gl_ok: None,
                                                                          wgpu_ok: None) -> None:
    f = _file(tmp_path, "flat.hlsl", FLAT)
    args = ["matrix", "--shader", str(f), "--entry", "PSMain", "--uniform", "Gain=1", "--size", "16x16",
            "--runtime", "gl", "--runtime", "wgpu"]
    res = lutao(*args, "--out", str(tmp_path / "c"))
    assert res.returncode == 1, res.stdout
    recs = _records(tmp_path / "c")
    assert len(recs) == 5 and all(r["status"] == "fail" and "every pixel is (1, 0.25, 0.5, 1)" in r["reason"]
                                  for r in recs.values())
    golden = artifacts.save_png(tmp_path / "g.png", np.broadcast_to(np.array([1, 0.25, 0.5], np.float32), (16, 16, 3)).copy())
    res = lutao(*args, "--out", str(tmp_path / "e"), "--expect", str(golden))
    assert res.returncode == 0, res.stdout + res.stderr
    assert {r["status"] for r in _records(tmp_path / "e").values()} == {"warn"}


def test_an_image_that_does_not_change_with_its_textures_black_fails(tmp_path: Path, gl_ok: None, wgpu_ok: None) -> None:
    f, img = _file(tmp_path, "blind.hlsl", BLIND), _image(tmp_path)
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--out", str(tmp_path / "c"), "--input",
                f"Source={img}", "--runtime", "gl", "--runtime", "wgpu")
    assert res.returncode == 1, res.stdout
    recs = _records(tmp_path / "c")
    assert recs and all(r["status"] == "fail" and "the same with every texture black (Source)" in r["reason"]
                        for r in recs.values()), {k: r.get("reason") for k, r in recs.items()}


def test_a_target_that_did_not_build_is_a_failing_row_and_targets_excuse_it(tmp_path: Path, gl_ok: None,
                                                                            wgpu_ok: None) -> None:
    f = _file(tmp_path, "steps.hlsl", UINT)
    args = ["matrix", "--shader", str(f), "--entry", "PSMain", "--uniform", "Steps=3", "--uniform", "Gain=1",
            "--size", "16x16", "--runtime", "gl", "--runtime", "wgpu"]
    res = lutao(*args, "--out", str(tmp_path / "all"))
    assert res.returncode == 1, res.stdout + res.stderr
    recs = _records(tmp_path / "all")
    assert recs["steps.default.es100"]["status"] == "not_built", recs["steps.default.es100"]
    assert all(r["status"] == "pass" for k, r in recs.items() if k != "steps.default.es100")
    res = lutao(*args, "--out", str(tmp_path / "some"), "--target", "es300", "--target", "wgsl")
    assert res.returncode == 0, res.stdout + res.stderr
    assert set(_records(tmp_path / "some")) == {"steps.default.es300", "steps.default.wgsl"}


def test_a_target_of_a_language_lutao_has_no_record_for_is_a_clean_no_backend_error(tmp_path: Path, monkeypatch) -> None:
    """A target record whose language has no Language record: the build says so, names the
    registry, exits 4 for that target, no traceback, and the other targets still build."""
    import dataclasses

    from harness import cli, targets
    fake = dataclasses.replace(targets.get("es300"), name="msl", language="msl")
    monkeypatch.setitem(targets.TARGETS, "msl", fake)
    f = _file(tmp_path, "flat.hlsl", FLAT)
    code = cli.main(["build", "--shader", str(f), "--entry", "PSMain", "--target", "msl", "--target", "es300",
                     "--out", str(tmp_path / "b"), "--keep-going"])
    assert code == 4
    err = (tmp_path / "b" / "glsl_es" / "flat.msl.frag.error.txt")
    text = err.read_text() if err.is_file() else ""
    assert "no backend for language 'msl'" in text and "Language record" in text, text
    assert (tmp_path / "b" / "glsl_es" / "flat.es300.frag").is_file()


@pytest.mark.parametrize(("source", "says"), [
    ("struct I { float4 p : SV_Position; nointerpolation float v : TEXCOORD0; };\n"
     "float4 main(I i) : SV_Target { return float4(i.v, 0, 0, 1); }\n", "has no flat (nointerpolation) inputs"),
    ("struct O { float4 a : SV_Target0; float4 b : SV_Target1; };\n"
     "O main(float4 p : SV_Position) { O o; o.a = p; o.b = p * 0.5; return o; }\n", "has no more than one colour output"),
    ("float4 main(float4 p : SV_Position, float c[2] : SV_ClipDistance) : SV_Target { return float4(c[0], 0, 0, 1); }\n",
     "has no clip or cull distances")])
def test_es100_names_the_hlsl_feature_it_lacks(tmp_path: Path, source: str, says: str) -> None:
    f = _file(tmp_path, "s.hlsl", source)
    res = lutao("build", "--shader", str(f), "--out", str(tmp_path / "b"), "--keep-going")
    assert f"es100 failed: {f} (main, default, es100): GLSL ES 1.00 (GLES2, WebGL 1) {says}" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr


TWO_CBUFFERS = """Texture2D Source;
SamplerState LinearClamp;
cbuffer Params { float Exposure; float3 Tint; };
cbuffer Screen { float2 TexelSize; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return float4(Source.Sample(LinearClamp, uv + TexelSize).rgb * exp2(Exposure) * Tint, 1.0);
}
"""


def test_a_program_with_two_cbuffers_is_a_row_that_says_why_not_a_refused_run(tmp_path: Path, gl_ok: None,
                                                                              wgpu_ok: None) -> None:
    f, img = _file(tmp_path, "two.hlsl", TWO_CBUFFERS), _image(tmp_path)
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--out", str(tmp_path / "c"), "--input",
                f"Source={img}", "--uniform", "Exposure=0.1", "--uniform", "Tint=1,0.5,1", "--uniform", "TexelSize=0,0",
                "--runtime", "gl", "--runtime", "wgpu")
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stdout + res.stderr
    recs = _records(tmp_path / "c")
    assert {k for k, r in recs.items() if r["status"] == "pass"} == {"two.default.es100", "two.default.es300"}
    assert all(r["status"] == "unsupported" and "one cbuffer" in r["reason"]
               for k, r in recs.items() if k.endswith(("naga", "wgsl", "unroll"))), recs
