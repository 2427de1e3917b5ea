"""Any shader in (issue 22, its first part): `lutao build --shader FILE --entry NAME` takes HLSL the
project did not write -- an entry point not called main, separate Texture2D/SamplerState, a named
cbuffer, two textures, a float and a bool define, `#include"x.h"`, a loop over a uniform count, an
explicit-LOD fetch -- builds every target it can legally reach, keeps what fails beside its error,
and writes manifests read from the generated programs, which the drivers here confirm."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from harness.toolchain import driver_check

from .conftest import lutao

SHADERS = Path(__file__).with_name("shaders")
CASES = {"tonemap": ("PSMain", ["--define", "EXPOSURE_BIAS=0.5"]), "bloom": ("FragUpsample", ["--define", "HIGH_QUALITY=true"]),
         "lod_fetch": ("Main", [])}


def _build(tmp_path: Path, name: str) -> tuple[object, Path]:
    entry, extra = CASES[name]
    out = tmp_path / name
    res = lutao("build", "--shader", str(SHADERS / f"{name}.hlsl"), "--entry", entry, "--out", str(out), "--keep-going",
                *extra)
    return res, out


def _manifests(out: Path) -> dict[str, dict]:
    return {f: json.loads((out / f / "manifest.json").read_text()) for f in ("glsl_es", "wgsl")}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_users_shader_builds_and_its_manifest_is_what_the_drivers_report(gl_ok: None, wgpu_ok: None,
                                                                          tmp_path: Path, name: str) -> None:
    res, out = _build(tmp_path, name)
    assert "Traceback" not in res.stderr, res.stderr
    man = _manifests(out)
    stages = {**man["glsl_es"]["stages"], **man["wgsl"]["stages"]}
    for f in stages:
        assert (out / ("wgsl" if f.endswith(".wgsl") else "glsl_es") / f).is_file()
    wgsl = man["wgsl"]["stages"][f"{name}.wgsl"]
    assert wgsl["entry_point"] == CASES[name][0] and wgsl["hlsl_entry"] == CASES[name][0]
    notes: list[str] = []
    assert driver_check.check(out, notes) == []
    if name == "tonemap":
        # A loop to a uniform count is not GLSL ES 1.00 (Appendix A): that target fails, and says so.
        assert res.returncode == 4 and "es100 failed" in res.stderr and "trip count is known only at run time" in res.stderr
        assert (out / "glsl_es" / "tonemap.es100.frag.failed").is_file()
        assert "trip count is known only at run time" in (out / "glsl_es" / "tonemap.es100.frag.error.txt").read_text()
        es3 = man["glsl_es"]["stages"]["tonemap.es300.frag"]
        assert {u["name"] for u in es3["uniforms"]} == {"_TonemapParams.Exposure", "_TonemapParams.WhitePoint",
                                                         "_TonemapParams.TapCount", "_TonemapParams.TexelSize"}
        assert [s["name"] for s in es3["samplers"]] == ["SPIRV_Cross_CombinedSceneColorLinearClamp"]
        assert es3["inputs"][0]["name"] != "scrPos"          # the shader's own varying, not lutao's name
        assert {b["kind"] for b in wgsl["bindings"]} == {"uniform_buffer", "texture", "sampler"}
    else:
        assert res.returncode == 0, res.stderr
    if name == "bloom":
        es1 = man["glsl_es"]["stages"]["bloom.es100.frag"]
        assert len(es1["samplers"]) == 2 and {u["member"] for u in es1["uniforms"]} == {"TexelSize", "Intensity"}
        assert sum(b["kind"] == "texture" for b in wgsl["bindings"]) == 2
    if name == "lod_fetch":
        es1 = man["glsl_es"]["stages"]["lod_fetch.es100.frag"]
        assert {"name": "GL_EXT_shader_texture_lod", "behaviour": "require"} in es1["extensions"]
        assert any("WebGL 1" in i for i in es1["incompatibilities"])
        assert any("GL_EXT_shader_texture_lod" in n for n in notes)      # llvmpipe's desktop GL lacks it


def test_a_manifest_that_misnames_what_the_driver_reports_fails_the_check(gl_ok: None, wgpu_ok: None,
                                                                         tmp_path: Path) -> None:
    _, out = _build(tmp_path, "bloom")
    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    p = bad / "glsl_es" / "manifest.json"
    m = json.loads(p.read_text())
    m["stages"]["bloom.es300.frag"]["uniforms"] = [u for u in m["stages"]["bloom.es300.frag"]["uniforms"]
                                                   if u["member"] != "Intensity"]
    p.write_text(json.dumps(m))
    w = bad / "wgsl" / "manifest.json"
    m = json.loads(w.read_text())
    for b in m["stages"]["bloom.wgsl"]["bindings"]:
        if b["kind"] == "sampler":
            b["binding"] += 7
    w.write_text(json.dumps(m))
    problems = driver_check.check(bad)
    assert any("_Globals.Intensity" in pr for pr in problems), problems
    assert any("bloom.wgsl" in pr and "refuses" in pr for pr in problems), problems


@pytest.mark.parametrize(("args", "code", "needle"), [
    (["--entry", "main"], 2, "no entry point 'main'"),
    (["--entry", "PSMain", "--define", "EXPOSURE BIAS"], 2, "NAME=VALUE"),
    (["--entry", "PSMain", "--stage", "geom"], 2, "choose from 'frag', 'vert'"),
    (["--entry", "PSMain", "--target", "es200"], 2, "unknown target"),
])
def test_bad_single_file_requests_are_one_message(tmp_path: Path, args: list[str], code: int, needle: str) -> None:
    res = lutao("build", "--shader", str(SHADERS / "tonemap.hlsl"), "--out", str(tmp_path / "o"), *args)
    assert res.returncode == code and needle in res.stderr and "Traceback" not in res.stderr, res.stderr


def test_single_file_options_need_shader_and_out(tmp_path: Path) -> None:
    res = lutao("build", "--entry", "PSMain", "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and "--entry goes with --shader" in res.stderr
    res = lutao("build", "--shader", str(SHADERS / "tonemap.hlsl"), "--entry", "PSMain")
    assert res.returncode == 2 and "--shader needs --out" in res.stderr


def test_without_keep_going_a_failing_target_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "o"
    res = lutao("build", "--shader", str(SHADERS / "tonemap.hlsl"), "--entry", "PSMain", "--out", str(out))
    assert res.returncode == 4 and "nothing was written" in res.stderr and not out.exists()
