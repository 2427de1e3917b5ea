"""Issue 30, found by a new user's trial: HLSL cbuffer arrays of floats, ints and float2s (blur
weights, tap offsets) reach WGSL. HLSL puts each element in its own 16-byte register, as WGSL's
uniform address space demands of an array, but WGSL's array<f32> strides 4 and array<vec2<f32>> 8,
so naga refused the module. lutao widens each such array to 4-vectors and reads an element's first
components where the shader loads it (spirv.widen_uniform_arrays, as Tint lowers them); the
manifest keeps the HLSL element type, so the same named values give the same image everywhere."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from .conftest import lutao
from .test_hlsl_uniforms import texels

SHADER = """Texture2D Source;
SamplerState PointClamp;
cbuffer Taps { float Exposure; float2 Offsets[3]; float Weights[3]; int Modes[2]; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float3 c = Source.Sample(PointClamp, uv).rgb * Weights[0] * Exposure;
    c += float3(Offsets[1], Offsets[2].y) * Weights[2] + float3(Offsets[0].x, Weights[1], 0.0);
    return float4(Modes[1] == 2 ? c.bgr : c, Modes[0] * 0.25);
}
"""
VALUES = {"Exposure": [1.1], "Offsets": [0.05, 0.3, 0.2, 0.1, 0.7, 0.4], "Weights": [0.6, 0.15, 0.5],
          "Modes": [3, 2]}


def golden(src: np.ndarray, v: dict[str, list[float]]) -> np.ndarray:
    o, w = np.asarray(v["Offsets"]).reshape(3, 2), v["Weights"]
    c = src * w[0] * v["Exposure"][0] + np.array([o[1, 0], o[1, 1], o[2, 1]]) * w[2] + np.array([o[0, 0], w[1], 0.0])
    c = c[..., ::-1] if v["Modes"][1] == 2 else c
    return np.concatenate([c, np.full((*c.shape[:-1], 1), v["Modes"][0] * 0.25)], axis=-1)


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("taps")
    (tmp / "taps.hlsl").write_text(SHADER)
    texels(tmp / "texels.png", 24)
    args = [a for k, v in VALUES.items() for a in ("--uniform", f"{k}={','.join(map(str, v))}")]
    res = lutao("matrix", "--shader", str(tmp / "taps.hlsl"), "--entry", "PSMain", "--out", str(tmp / "conf"),
                "--input", f"Source={tmp / 'texels.png'}", "--sampler", "PointClamp=nearest", *args)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return tmp / "conf"


def test_the_wgsl_manifest_gives_each_array_its_hlsl_element_type(run: Path, gl_ok: None, wgpu_ok: None) -> None:
    for stage in json.loads((run / "build" / "wgsl" / "manifest.json").read_text())["stages"].values():
        [ubo] = [b for b in stage["bindings"] if b["kind"] == "uniform_buffer"]
        got = {m["name"]: (m["type"], m["offset"], m.get("count"), m.get("stride")) for m in ubo["members"]}
        assert got == {"Exposure": ("f32", 0, None, None), "Offsets": ("vec2<f32>", 16, 3, 16),
                       "Weights": ("f32", 64, 3, 16), "Modes": ("i32", 112, 2, 16)}, got
        assert "array<vec4<f32>, 3>" in (run / "build" / "wgsl" / stage["file"]).read_text()


def test_the_same_named_values_give_the_golden_image_on_every_target(run: Path, gl_ok: None, wgpu_ok: None) -> None:
    from harness.conformance.inputs import read_image
    records = json.loads((run / "results.json").read_text())["records"]
    drawn = [r for r in records if r["status"] == "pass"]
    assert {r["target"] for r in drawn} == {"es100", "es300", "es300-naga", "wgsl", "wgsl-unroll"}, \
        [(r["key"], r["status"]) for r in records]
    src = read_image(run.parent / "texels.png")[0][..., :3].astype(np.float64) / 255.0
    want = golden(src, VALUES)
    # What a widening that read each element's second component would draw: far from the golden.
    wrong = golden(src, VALUES | {"Weights": [0.0, 0.0, 0.0], "Offsets": [0.3, 0.3, 0.1, 0.1, 0.4, 0.4]})
    assert np.abs(want - wrong).max() > 0.1
    for r in drawn:
        got = read_image(Path(r["images"]["exr"]))[0].astype(np.float64)
        assert np.abs(got - np.float16(want).astype(np.float64)).max() <= 2.5e-4, r["key"]


@pytest.mark.parametrize(("hlsl", "words"), [
    ("cbuffer P { float W[4]; };\nfloat S(float w[4]) { return w[0] + w[3]; }\n"
     "float4 PSMain(float2 uv : TEXCOORD0) : SV_Target { float w[4] = W; return float4(S(w), uv, 1); }\n",
     "read it element by element, or declare it float4[]"),
    ("cbuffer P { float2x2 M; };\nfloat4 PSMain(float2 uv : TEXCOORD0) : SV_Target { return float4(mul(M, uv), 0, 1); }\n",
     "store the matrix as a float4 (m00, m01, m10, m11)"),
])
def test_what_wgsl_cannot_take_is_refused_in_lutaos_words(tmp_path: Path, hlsl: str, words: str) -> None:
    (tmp_path / "s.hlsl").write_text(hlsl)
    res = lutao("build", "--shader", str(tmp_path / "s.hlsl"), "--entry", "PSMain", "--keep-going",
                "--out", str(tmp_path / "o"))
    assert res.returncode == 4 and "Traceback" not in res.stderr, res.stderr
    assert "wgsl failed" in res.stderr and words in res.stderr and "naga failed (exit" not in res.stderr, res.stderr
    assert (tmp_path / "o" / "glsl_es" / "s.es300.frag").is_file()       # GL takes it as it is
