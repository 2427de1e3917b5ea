"""HLSL cbuffers as engines write them (issue 30): HLSL's packing (`float; float3` puts the float3 at
4), arrays of vectors, every target built, the manifest giving each target's offsets, strides and
padded size, and the same named values giving the same image on every runtime, equal to a NumPy
golden."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from harness.toolchain import spirv

from .conftest import lutao

SHADER = """// An engine-style grade: HLSL packing puts Tint at 4, Shift at 16, Gain at 24, Weights at 32.
Texture2D Source;
SamplerState PointClamp;
cbuffer Grade { float Exposure; float3 Tint; float2 Shift; float Gain; float4 Weights[3]; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float3 c = Source.Sample(PointClamp, uv + Shift * 0.01).rgb * exp2(Exposure) * Tint * Gain;
    c += Weights[0].rgb * 0.1 + Weights[2].xyz * 0.05;
    return float4(c, 1.0);
}
"""
VALUES = {"Exposure": [0.25], "Tint": [0.9, 0.7, 0.5], "Shift": [0.0, 0.0], "Gain": [1.2],
          "Weights": [0.1, 0.2, 0.3, 0.0, 0.4, 0.5, 0.6, 0.0, 0.7, 0.8, 0.9, 0.0]}
def texels(path: Path, side: int) -> np.ndarray:
    """A seeded image of distinct texels, drawn at its own size with point sampling: each pixel
    reads exactly its texel, so a golden is the formula applied texel by texel (an image that varies,
    as the conformance run demands)."""
    img = np.random.default_rng(5).integers(20, 235, (side, side, 3), dtype=np.uint8)
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), oiio.ImageSpec(side, side, 3, "uint8"))
    out.write_image(img)
    out.close()
    return img.astype(np.float64) / 255.0


def golden(src: np.ndarray, values: dict[str, list[float]]) -> np.ndarray:
    w = np.asarray(values["Weights"]).reshape(3, 4)
    return src * 2.0 ** values["Exposure"][0] * np.asarray(values["Tint"]) * values["Gain"][0] + w[0, :3] * 0.1 + w[2, :3] * 0.05


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("grade")
    (tmp / "grade.hlsl").write_text(SHADER)
    texels(tmp / "texels.png", 40)
    args = [a for k, v in VALUES.items() for a in ("--uniform", f"{k}={','.join(map(str, v))}")]
    res = lutao("matrix", "--shader", str(tmp / "grade.hlsl"), "--entry", "PSMain", "--out", str(tmp / "conf"),
                "--input", f"Source={tmp / 'texels.png'}", "--sampler", "PointClamp=nearest", *args)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return tmp / "conf"


def test_every_target_builds_and_the_manifest_gives_its_layout(run: Path, gl_ok: None, wgpu_ok: None) -> None:
    wgsl = json.loads((run / "build" / "wgsl" / "manifest.json").read_text())["stages"]
    for stage in wgsl.values():
        [ubo] = [b for b in stage["bindings"] if b["kind"] == "uniform_buffer"]
        # WGSL's uniform layout, not HLSL's: naga refused HLSL's offsets outright.
        assert [(m["name"], m["offset"]) for m in ubo["members"]] == [
            ("Exposure", 0), ("Tint", 16), ("Shift", 32), ("Gain", 40), ("Weights", 48)]
        assert ubo["members"][-1]["count"] == 3 and ubo["members"][-1]["stride"] == 16 and ubo["size"] == 96
    gl = json.loads((run / "build" / "glsl_es" / "manifest.json").read_text())["stages"]
    naga = gl["grade.es300-naga.frag"]["uniform_blocks"][0]
    assert [m["offset"] for m in naga["members"]] == [0, 16, 32, 40, 48] and naga["size"] == 96
    for f in ("grade.es100.frag", "grade.es300.frag"):
        weights = next(u for u in gl[f]["uniforms"] if u["member"] == "Weights")
        assert weights["name"] == "_Grade.Weights" and weights["count"] == 3 and weights["type"] == "vec4"


def test_the_same_named_values_give_the_golden_image_on_every_runtime(run: Path, gl_ok: None, wgpu_ok: None) -> None:
    from harness.conformance.inputs import read_image
    results = json.loads((run / "results.json").read_text())
    drawn = [r for r in results["records"] if r["status"] == "pass"]
    runtimes = {r["runtime"] for r in drawn}
    assert {"gl", "wgpu"} <= runtimes and len(drawn) >= 5, [(r["key"], r["status"]) for r in results["records"]]
    src = read_image(run.parent / "texels.png")[0][..., :3].astype(np.float64) / 255.0
    want = golden(src, VALUES)
    wrong = golden(src, VALUES | {"Weights": VALUES["Weights"][:8] + [0.0] * 4})   # element 2 never uploaded
    assert np.abs(want - wrong).max() > 0.03
    for r in drawn:
        img, _ = read_image(Path(r["images"]["exr"]))
        got = img[..., :3].astype(np.float64)
        # The run's EXR holds binary16: within half a step of it (2.5e-4 at 0.5-1; 1% of Tint is 3e-3).
        assert np.abs(got - np.float16(want).astype(np.float64)).max() <= 2.5e-4, (r["key"], got[0, 0], want[0, 0])


def test_a_legal_block_is_left_as_it_is_and_an_illegal_one_moves_to_wgsl_offsets() -> None:
    head = """OpDecorate %arr ArrayStride 16
OpMemberDecorate %B 0 Offset 0
OpMemberDecorate %B 1 Offset {tint}
OpMemberDecorate %B 2 Offset {arr}
OpDecorate %B Block
%float = OpTypeFloat 32
%v3float = OpTypeVector %float 3
%v4float = OpTypeVector %float 4
%uint = OpTypeInt 32 0
%uint_2 = OpConstant %uint 2
%arr = OpTypeArray %v4float %uint_2
%B = OpTypeStruct %float %v3float %arr
%ptr = OpTypePointer Uniform %B
"""
    legal = head.format(tint=16, arr=32)
    assert spirv.relayout_uniform_blocks(legal) == legal
    moved = spirv.relayout_uniform_blocks(head.format(tint=4, arr=16))
    assert "OpMemberDecorate %B 1 Offset 16" in moved and "OpMemberDecorate %B 2 Offset 32" in moved
    # A 16-bit member: no layout is guessed; naga's own refusal then names it.
    half = head.format(tint=4, arr=16).replace("%float = OpTypeFloat 32", "%float = OpTypeFloat 16")
    assert spirv.relayout_uniform_blocks(half) == half


MATRIX = """// A colour matrix as engines write one (HLSL's default column_major packing) and one row_major.
Texture2D Source;
SamplerState PointClamp;
cbuffer Grade { float Gain; float3x3 Mix; row_major float3x3 Mix2; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float3 c = Source.Sample(PointClamp, uv).rgb;
    return float4((mul(Mix, c) + 0.5 * mul(c, Mix2)) * Gain, 1.0);
}
"""
# Non-symmetric, every entry distinct: a transposed upload changes every channel.
MIX = [0.9, 0.1, 0.05, 0.2, 0.7, 0.15, 0.02, 0.3, 0.6]
MIX2 = [0.5, -0.1, 0.2, 0.05, 0.4, -0.2, 0.3, 0.1, 0.25]


def test_a_matrix_set_by_name_gives_the_golden_image_on_every_target_and_runtime(tmp_path: Path, gl_ok: None,
                                                                               wgpu_ok: None) -> None:
    from harness.conformance.inputs import read_image
    (tmp_path / "m.hlsl").write_text(MATRIX)
    texels(tmp_path / "texels.png", 24)
    res = lutao("matrix", "--shader", str(tmp_path / "m.hlsl"), "--entry", "PSMain", "--out", str(tmp_path / "conf"),
                "--input", f"Source={tmp_path / 'texels.png'}", "--sampler", "PointClamp=nearest", "--uniform", "Gain=1.25",
                "--uniform", "Mix=" + ",".join(map(str, MIX)), "--uniform", "Mix2=" + ",".join(map(str, MIX2)))
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-2000:]
    c = read_image(tmp_path / "texels.png")[0][..., :3].astype(np.float64) / 255.0
    # mul(Mix, c) per texel is c @ Mix.T; mul(c, Mix2) is c @ Mix2.
    want = (c @ np.reshape(MIX, (3, 3)).T + 0.5 * (c @ np.reshape(MIX2, (3, 3)))) * 1.25
    transposed = (c @ np.reshape(MIX, (3, 3)) + 0.5 * (c @ np.reshape(MIX2, (3, 3)))) * 1.25
    assert np.abs(want - transposed).max() > 0.05        # the golden can tell a transposed upload
    records = json.loads((tmp_path / "conf" / "results.json").read_text())["records"]
    assert {r["runtime"] for r in records} >= {"gl", "wgpu"} and len(records) >= 5
    for r in records:
        assert r["status"] == "pass", (r["key"], r.get("reason"))
        img, _ = read_image(Path(r["images"]["exr"]))
        got = img[..., :3].astype(np.float64)
        assert np.abs(got - np.float16(want).astype(np.float64)).max() <= 2.5e-4, (r["key"], got[0, 0], want[0, 0])
    man = json.loads((tmp_path / "conf" / "build" / "glsl_es" / "manifest.json").read_text())["stages"]
    orders = {f: {u["member"]: u["matrix_order"] for u in st["uniforms"] if "matrix_order" in u}
              for f, st in man.items() if st["uniforms"]}
    assert orders["m.es100.frag"] == {"Mix": "columns", "Mix2": "rows"} and orders["m.es300.frag"] == {"Mix": "rows", "Mix2": "rows"}
