"""Features a target cannot express, or its translator cannot carry there, are refused by lutao in
one sentence that names the HLSL feature, the target's language and what to do, before a translator
speaks in its own words (harness/languages.py: FEATURES, each Language's `lacks`, LIMITS). Each
snippet is engine-style HLSL of this project's own; the causes are those of glslang's HLSL tests
through bench/hlsl_corpus.py."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from harness import languages

from .conftest import lutao

UINT_FRAME = """cbuffer Frame { uint FrameIndex; };
float4 PSMain(float4 pos : SV_Position) : SV_Target
{
    return float4((FrameIndex & 7u) / 7.0, 0.0, 0.0, 1.0);
}
"""
DECAL_ARRAY = """Texture2D Decals[3];
SamplerState LinearClamp;
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return Decals[0].Sample(LinearClamp, uv) * 0.5 + Decals[2].Sample(LinearClamp, uv) * 0.5;
}
"""
DECAL_PICK = """sampler2D Decals[4];
cbuffer Material { int DecalIndex; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return tex2D(Decals[DecalIndex], uv);
}
"""
ACCUMULATE = """RWTexture2D<float4> History : register(u1);
float4 PSMain(float4 pos : SV_Position) : SV_Target
{
    float4 c = float4(pos.xy / 64.0, 0.0, 1.0);
    History[int2(pos.xy)] = c;
    return c;
}
"""
COVERAGE_OUT = """float4 PSMain(float4 pos : SV_Position, out uint coverage : SV_Coverage) : SV_Target
{
    coverage = pos.x > 8.0 ? 0xFu : 0x3u;
    return float4(1.0, 0.0, 0.0, 1.0);
}
"""
BLUR_WEIGHTS = """Texture2D Source;
SamplerState PointClamp;
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float w[3][3] = { { 1, 2, 1 }, { 2, 4, 2 }, { 1, 2, 1 } };
    float4 sum = 0;
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 3; ++x)
            sum += w[y][x] * Source.Sample(PointClamp, uv + float2(x - 1, y - 1) / 256.0);
    return sum / 16.0;
}
"""
SKEW = """cbuffer Camera { float4x2 Skew; };
float4 PSMain(float4 pos : SV_Position) : SV_Target
{
    return float4(mul(float4(pos.xy, 0.0, 1.0), Skew), 0.0, 1.0);
}
"""
TAPS = """[[vk::constant_id(0)]] const int Taps = 4;
float4 PSMain(float4 pos : SV_Position) : SV_Target
{
    return float4((Taps * 2) / 16.0, 0.0, 0.0, 1.0);
}
"""
SAMPLE_EVAL = """float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return float4(EvaluateAttributeAtSample(uv, 1), 0.0, 1.0);
}
"""
GBUFFER = """[[vk::input_attachment_index(0)]] SubpassInput<float4> Albedo;
float4 PSMain(float4 pos : SV_Position) : SV_Target
{
    return Albedo.SubpassLoad() * 0.5;
}
"""
DEPTH_OUT = """float4 PSMain(float4 pos : SV_Position, out float depth : SV_Depth) : SV_Target
{
    depth = pos.z * 0.5;
    return float4(pos.zzz, 1.0);
}
"""
TEMPORAL = """RWTexture2D<float4> History : register(u1);
float4 PSMain(float4 pos : SV_Position) : SV_Target
{
    int2 p = int2(pos.xy);
    float4 c = float4(pos.xy / 64.0, 0.0, 1.0);
    History[p] = lerp(History[p], c, 0.1);
    return c;
}
"""
OBJECT_ID = """cbuffer Draw { int ObjectId; };
int PSMain(float4 pos : SV_Position) : SV_Target
{
    return ObjectId;
}
"""
LUMA = """Texture2D Source;
SamplerState LinearClamp;
float PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return dot(Source.Sample(LinearClamp, uv).rgb, float3(0.299, 0.587, 0.114));
}
"""
WEIGHTS_IN = """float4 PSMain(float4 pos : SV_Position, float4 w[2] : TEXCOORD0) : SV_Target
{
    return w[0] * 0.5 + w[1] * 0.5;
}
"""
DEPTH_HINT = """float4 PSMain(float4 pos : SV_Position, out float depth : SV_DepthGreaterEqual) : SV_Target
{
    depth = pos.z + 0.01;
    return float4(pos.zzz, 1.0);
}
"""
VALID_MASK = """struct PSOut { float4 Color : SV_Target0; bool Valid : SV_Target1; };
PSOut PSMain(float4 pos : SV_Position)
{
    PSOut o;
    o.Color = float4(pos.xy / 64.0, 0.0, 1.0);
    o.Valid = pos.x > 4.0;
    return o;
}
"""

ES100, ES300, WGSL = (languages.get(n).title for n in ("es100", "es300", "wgsl"))


@pytest.mark.parametrize(("source", "target", "says"), [
    (UINT_FRAME, "es100", f"{ES100} has no unsigned integers (`uint` values); build it for es300,"),
    (DECAL_ARRAY, "wgsl", f"{WGSL} has no arrays of textures, samplers or buffers"),
    (DECAL_ARRAY, "es300", f"SPIRV-Cross cannot carry arrays of separate textures or samplers (`Texture2D t[4]` or "
                           f"`SamplerState s[2]` (not a sampler2D array)) into {ES300}, which has it"),
    (DECAL_ARRAY, "es300-naga", "naga cannot carry arrays of textures, samplers or buffers"),
    (DECAL_PICK, "es300", f"{ES300} has no arrays of textures indexed by a variable"),
    (ACCUMULATE, "es300", f"{ES300} has no RW textures"),
    (COVERAGE_OUT, "es300", f"{ES300} has no SV_Coverage (an SV_Coverage input or output (the sample mask)) "
                            "(gl_SampleMask is GLES 3.2"),
    (COVERAGE_OUT, "wgsl", f"naga cannot carry SV_Coverage (an SV_Coverage input or output (the sample mask)) "
                           f"into {WGSL}, which has it"),
    (BLUR_WEIGHTS, "es300", f"{ES300} has no arrays of arrays (a multi-dimensional array such as `float4 a[2][3]`); "
                            "build it for wgsl, wgsl-unroll only"),
    (SKEW, "es100", f"{ES100} has no non-square matrices"),
    (SKEW, "wgsl", "naga cannot carry non-square matrices in a cbuffer"),
    (TAPS, "wgsl", "naga cannot carry specialization constant expressions"),
    (SAMPLE_EVAL, "wgsl", f"{WGSL} has no attribute evaluation at a sample or offset (EvaluateAttributeAtSample, "
                          "EvaluateAttributeAtCentroid, EvaluateAttributeSnapped); no target lutao writes can take it"),
    (GBUFFER, "es300", f"{ES300} has no subpass inputs"),
    (DEPTH_OUT, "es100", f"{ES100} has no SV_Depth (an SV_Depth output (gl_FragDepth)); build it for es300,"),
    (TEMPORAL, "wgsl", f"{WGSL} has no read-write RW textures of more than one 32-bit channel"),
    (OBJECT_ID, "es100", f"{ES100} has no integer colour outputs (an int or uint SV_Target) (gl_FragColor is a vec4)"),
    (LUMA, "es100", f"SPIRV-Cross cannot carry colour outputs narrower than float4 (a float, float2 or float3 SV_Target) "
                    f"into {ES100}: it assigns"),
    (WEIGHTS_IN, "wgsl", f"{WGSL} has no arrays as inputs or outputs"),
    (WEIGHTS_IN, "es300-naga", "naga cannot carry arrays as inputs or outputs"),
    (DEPTH_HINT, "es300-naga", f"naga cannot carry conservative depth (SV_DepthGreaterEqual or SV_DepthLessEqual) into "
                               f"{ES300}: its GLSL writer requires GL_EXT_conservative_depth"),
    (VALID_MASK, "wgsl", "glslang wrote SPIR-V that spirv-val rejects (If OpTypeBool is stored"),
])
def test_a_feature_the_target_cannot_take_is_one_lutao_sentence(tmp_path: Path, source: str, target: str,
                                                                says: str) -> None:
    f = tmp_path / "s.hlsl"
    f.write_text(source)
    res = lutao("build", "--shader", str(f), "--entry", "PSMain", "--target", target, "--out", str(tmp_path / "b"),
                "--keep-going")
    assert res.returncode == 4, res.stderr
    line = f"{target} failed: {f} (PSMain, default, {target}): "
    assert res.stderr.count(line) == 1 and f"{line}{says}" in res.stderr, res.stderr
    # lutao's words only: no translator's text reached the user.
    for theirs in ("SPIRV-Cross threw", "): naga failed", "tint validator", "ERROR: 0:", "error: line"):
        assert theirs not in res.stderr, res.stderr


def test_a_target_that_can_take_it_still_builds(tmp_path: Path) -> None:
    """A feature one language lacks is no refusal of the others: the 3x3 weights build for WGSL."""
    f = tmp_path / "s.hlsl"
    f.write_text(BLUR_WEIGHTS)
    res = lutao("build", "--shader", str(f), "--entry", "PSMain", "--target", "wgsl", "--target", "es300",
                "--out", str(tmp_path / "b"), "--keep-going")
    assert (tmp_path / "b" / "wgsl" / "s.wgsl").is_file(), res.stderr
    assert "es300 failed" in res.stderr and "has no arrays of arrays" in res.stderr


def test_every_feature_a_language_lacks_or_a_translator_cannot_carry_is_one_record() -> None:
    for lang in languages.LANGUAGES.values():
        assert lang.lacks <= set(languages.FEATURES), lang.name
    for lim in languages.LIMITS:
        assert lim.feature in languages.FEATURES and lim.translator in languages.TRANSLATORS


BOOL_LOGIC = """cbuffer Masks { float4 A; float4 B; };
float4 PSMain(float4 pos : SV_Position) : SV_Target
{
    bool4 a = frac(pos.xyxy / 4.0) > A;
    bool4 b = frac(pos.yxyx / 2.0) > B;
    return float4(a && b) * 0.5 + float4(a || b) * 0.25;
}
"""


def test_bool_vector_logic_reaches_wgsl_and_draws_what_the_glsl_targets_draw(tmp_path: Path, gl_ok: None,
                                                                             wgpu_ok: None) -> None:
    """naga's reader takes `bool4 && bool4` for WGSL's scalar `&&` and refuses it; lutao lowers it to
    a select (spirv.lower_vector_logic) and the WGSL image equals SPIRV-Cross's on every pixel, while
    es300-naga (whose GLSL writer makes that select a bool mix()) is refused in lutao's words."""
    f = tmp_path / "logic.hlsl"
    f.write_text(BOOL_LOGIC)
    res = lutao("matrix", "--shader", str(f), "--entry", "PSMain", "--uniform", "A=0.3,0.6,0.2,0.7",
                "--uniform", "B=0.4,0.1,0.6,0.3", "--size", "8x8", "--out", str(tmp_path / "m"))
    recs = {r["key"]: r for r in json.loads((tmp_path / "m" / "results.json").read_text())["records"]}
    for key in ("logic.default.es300", "logic.default.wgsl", "logic.default.wgsl-unroll"):
        assert recs[key]["status"] == "pass", (key, recs[key], res.stdout)
    naga = recs["logic.default.es300-naga"]
    assert naga["status"] == "not_built" and "naga cannot carry logical operators on bool vectors" in naga["reason"]


def test_mixed_sign_integer_operations_are_done_in_one_type_with_bitcasts() -> None:
    """spirv.bitcast_mixed_sign: the operation runs in the type that defines it (uint for a logical
    shift, int for an arithmetic one, else the first operand's) and the result is bitcast back; a
    consistent operation is left as glslang wrote it."""
    from harness.toolchain import spirv
    head = ("%uint = OpTypeInt 32 0\n%int = OpTypeInt 32 1\n%u = OpLoad %uint %pu\n%i = OpLoad %int %pi\n"
            "%int_2 = OpConstant %int 2\n")
    out = spirv.bitcast_mixed_sign(head + "%r = OpShiftRightLogical %int %u %int_2\n"
                                          "%s = OpShiftRightArithmetic %uint %u %int_2\n"
                                          "%t = OpIAdd %uint %u %i\n%v = OpIAdd %int %i %int_2\n")
    assert "%lutao_bitcast_1 = OpShiftRightLogical %uint %u %int_2\n%r = OpBitcast %int %lutao_bitcast_1" in out
    assert ("%lutao_bitcast_2 = OpBitcast %int %u\n%lutao_bitcast_3 = OpShiftRightArithmetic %int %lutao_bitcast_2 "
            "%int_2\n%s = OpBitcast %uint %lutao_bitcast_3") in out
    assert "%lutao_bitcast_4 = OpBitcast %uint %i\n%t = OpIAdd %uint %u %lutao_bitcast_4" in out
    assert "%v = OpIAdd %int %i %int_2" in out


RAW_PARAMS = """ByteAddressBuffer Params : register(t0);
float4 PSMain(float4 pos : SV_Position) : SV_Target
{
    uint offset = uint(pos.x) & 12u;
    return float4(asfloat(Params.Load(offset)), asfloat(Params.Load(offset + 4)), 0.0, 1.0);
}
"""


def test_a_byte_address_buffer_reaches_wgsl(tmp_path: Path) -> None:
    """naga refused glslang's `int` address of a uint offset ("Add can't work with ... Uint ... and
    ... Sint"); with the bitcasts it builds (the drivers' check does not yet bind a storage buffer)."""
    f = tmp_path / "raw.hlsl"
    f.write_text(RAW_PARAMS)
    res = lutao("build", "--shader", str(f), "--entry", "PSMain", "--target", "wgsl", "--out", str(tmp_path / "b"),
                "--keep-going")
    wgsl = tmp_path / "b" / "wgsl" / "raw.wgsl"
    assert wgsl.is_file() and "wgsl failed" not in res.stderr, res.stderr
