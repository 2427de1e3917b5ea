"""Vertex + fragment pairs as engines write them (issue 30): a VSMain/PSMain file, found by
`lutao init`, built for every target, its varyings linked by HLSL semantic (GL by name, WGSL by
location) whatever order each stage declares them in; every pair of a build linked on the drivers,
and a broken link caught."""

from __future__ import annotations

import json
from pathlib import Path

from harness.toolchain import driver_check

from .conftest import lutao

SPRITE = """// A sprite pair: loose globals, a matrix, and a fragment input struct of its own whose members
// come in another order than the vertex output's (they link by semantic, as in D3D).
float4x4 _MVP;
float4 _Tint;
Texture2D _MainTex;
SamplerState sampler_MainTex;
struct VSIn { float3 pos : POSITION; float2 uv : TEXCOORD0; float4 col : COLOR0; };
struct VSOut { float4 pos : SV_Position; float2 uv : TEXCOORD0; float3 world : WORLDPOS; float4 col : COLOR0; };
struct PSIn { float4 pos : SV_Position; float4 col : COLOR0; float3 world : WORLDPOS; float2 uv : TEXCOORD0; };
VSOut VSMain(VSIn i)
{
    VSOut o;
    o.pos = mul(_MVP, float4(i.pos, 1.0));
    o.uv = i.uv;
    o.world = i.pos * 0.5;
    o.col = i.col;
    return o;
}
float4 PSMain(PSIn i) : SV_Target
{
    return _MainTex.Sample(sampler_MainTex, i.uv) * i.col * _Tint + float4(i.world, 0.0) * 0.1;
}
"""


def _package(tmp: Path) -> Path:
    (tmp / "fx").mkdir()
    (tmp / "fx" / "sprite.hlsl").write_text(SPRITE)
    res = lutao("init", str(tmp / "fx"))
    assert res.returncode == 0, res.stderr
    return tmp / "fx"


def test_init_finds_both_entry_points_with_their_stages(tmp_path: Path) -> None:
    text = (_package(tmp_path) / "lutao.toml").read_text()
    assert 'entry = "VSMain"\nstage = "vert"' in text and 'entry = "PSMain"\nstage = "frag"' in text


def test_a_pair_builds_and_links_on_every_target(tmp_path: Path, gl_ok: None, wgpu_ok: None) -> None:
    pkg = _package(tmp_path)
    out = tmp_path / "build"
    res = lutao("build", "--src", str(pkg), "--out", str(out))
    assert res.returncode == 0, res.stdout + res.stderr
    pairs = driver_check.pairs(out)
    assert sorted(v["target"] for v, _ in pairs) == ["es100", "es300", "es300-naga", "wgsl", "wgsl-unroll"]
    assert [p for v, f in pairs for p in driver_check.check_pair(v, f, [])] == []
    gl = json.loads((out / "glsl_es" / "manifest.json").read_text())["stages"]
    vert = gl["sprite_vsmain.es100.vert"]
    assert {o["name"] for o in vert["outputs"]} == {"v_TEXCOORD0", "v_WORLDPOS", "v_COLOR0"}
    assert {i["name"] for i in vert["inputs"]} == {"a_POSITION", "a_TEXCOORD0", "a_COLOR0"}
    assert {i["name"] for i in gl["sprite_psmain.es100.frag"]["inputs"]} == {"v_TEXCOORD0", "v_WORLDPOS", "v_COLOR0"}
    wgsl = (out / "wgsl" / "sprite_vsmain.wgsl").read_text()
    assert "@location(0) v_TEXCOORD0" in wgsl and "@location(8) v_COLOR0" in wgsl and "member_1" not in wgsl


def test_a_broken_link_is_caught_on_gl_and_wgpu(tmp_path: Path, gl_ok: None, wgpu_ok: None) -> None:
    pkg = _package(tmp_path)
    out = tmp_path / "build"
    assert lutao("build", "--src", str(pkg), "--out", str(out)).returncode == 0
    fs = out / "glsl_es" / "sprite_psmain.es300.frag"
    fs.write_text(fs.read_text().replace("v_COLOR0", "v_COLOR1"))
    wf = out / "wgsl" / "sprite_psmain.wgsl"
    wf.write_text(wf.read_text().replace("@location(8)", "@location(9)"))
    problems = driver_check.check(out)
    assert any("sprite_psmain.es300.frag" in p and "do not link" in p for p in problems), problems
    assert any("sprite_psmain.wgsl" in p and "no pipeline" in p for p in problems), problems
    assert not any("es100" in p or "wgsl-unroll" in p for p in problems), problems


def test_the_conformance_run_takes_and_demands_a_uniform_only_the_vertex_stage_reads(tmp_path: Path, gl_ok: None,
                                                                                     wgpu_ok: None) -> None:
    """The pair is drawn with its own vertex stage (tests/test_pairs_drawn.py), so what only that
    stage reads is set, and demanded."""
    import numpy as np

    from harness.stages import artifacts
    pkg = _package(tmp_path)
    img = artifacts.save_png(tmp_path / "img.png", np.random.default_rng(2).random((20, 20, 3)).astype(np.float32))
    args = ["matrix", "--src", str(pkg), "--input", f"_MainTex={img}", "--uniform", "_Tint=1,0.5,0.25,1",
            "--runtime", "gl", "--runtime", "wgpu"]
    with_mvp = lutao(*args, "--uniform", "_MVP=" + ",".join(["1", "0", "0", "0", "0"] * 3 + ["1"]),
                     "--out", str(tmp_path / "a"))
    assert with_mvp.returncode == 0, with_mvp.stdout + with_mvp.stderr
    missing = lutao(*args, "--out", str(tmp_path / "b"))
    assert missing.returncode == 2 and "read the uniforms _MVP" in missing.stderr, missing.stderr
    typo = lutao(*args, "--uniform", "_MVQ=1", "--out", str(tmp_path / "c"))
    assert typo.returncode == 2 and "_MVQ" in typo.stderr and "no program reads it" in typo.stderr
