"""CONTRIBUTING.md's recipes, each done as the recipe says: a target, a runtime, an engine, a peer, a
reference model for a catalog shader, a user's model under `lutao.models`, and a catalog shader.
Each registers into lutao's own registry in this process (monkeypatch undoes it) or edits a
temporary copy, then runs the real build, conformance run or export and checks what came out."""

from __future__ import annotations

import json
import os
import re
import shutil
import types
from pathlib import Path

import numpy as np
import pytest

from harness import cli, runtimes, targets
from harness.errors import LutaoError

from .checkout import REPO_ROOT
from .conftest import lutao

# A user's fragment shader with a constant-trip loop (so an unrolled target is told from a looped one).
INVERT = """Texture2D Src;
SamplerState PointClamp;
cbuffer Params { float Gain; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float3 c = 0;
    [loop] for (int k = 0; k < 4; k++)
        c += Src.Sample(PointClamp, uv).rgb;
    return float4(1.0 - 0.25 * c * Gain, 1.0);
}
"""

PACKAGE = """[package]
name = "fx"

[[shader]]
name = "invert"
source = "invert.hlsl"
entry = "PSMain"
stage = "frag"
"""


def _package(root: Path) -> Path:
    root.mkdir(parents=True)
    (root / "invert.hlsl").write_text(INVERT)
    (root / "lutao.toml").write_text(PACKAGE)
    return root


def _image(path: Path) -> Path:
    import OpenImageIO as oiio
    rng = np.random.default_rng(3)
    px = rng.uniform(0, 1, (24, 32, 4)).astype(np.float32)
    px[..., 3] = 1.0
    assert oiio.ImageBuf(px).write(str(path), "uint8")
    return path


def _records(out: Path) -> dict[str, dict]:
    return {r["key"]: r for r in json.loads((out / "results.json").read_text())["records"]}


# --- a target --------------------------------------------------------------------------------------

def test_a_target_that_reuses_a_language_is_one_record(gl_ok: None, wgpu_ok: None, monkeypatch: pytest.MonkeyPatch,
                                                        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A new Target in harness/targets.py (ES 3.00 by SPIRV-Cross, every loop unrolled) is built for
    a package that names no targets, validated and checked on the driver like the others, and the
    conformance run draws and judges it beside them."""
    monkeypatch.setitem(targets.TARGETS, "es300-unroll", targets.Target(
        "es300-unroll", "glsl_es", "es300", "spirv-cross", "gl", "struct", "vert", "frag", unroll=True,
        doc="GLSL ES 3.00 with every loop unrolled in SPIR-V"))
    pkg, out = _package(tmp_path / "fx"), tmp_path / "build"
    assert cli.main(["build", "--src", str(pkg), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "built 6 programs" in said and "GL programs linked" in said, said
    looped = (out / "glsl_es" / "invert.es300.frag").read_text()
    unrolled = (out / "glsl_es" / "invert.es300-unroll.frag").read_text()
    assert "for (" in looped and "for (" not in unrolled           # the record's `unroll` took effect
    man = json.loads((out / "glsl_es" / "manifest.json").read_text())["stages"]
    assert man["invert.es300-unroll.frag"]["target"] == "es300-unroll"
    assert man["invert.es300-unroll.frag"]["language"] == "es300"
    run = tmp_path / "run"
    rc = cli.main(["matrix", "--programs", str(out), "--input", f"Src={_image(tmp_path / 'src.png')}",
                   "--uniform", "Gain=1", "--runtime", "gl", "--out", str(run)])
    recs = _records(run)
    assert rc == 0, recs
    assert recs["invert.default.es300-unroll"]["status"] == "pass" and recs["invert.default.es300"]["status"] == "pass"


# --- a runtime -------------------------------------------------------------------------------------

def test_a_runtime_is_one_record_with_its_runner(gl_ok: None, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """A new Runtime in harness/runtimes.py, naming its runner module, is offered for its languages,
    draws in the conformance run beside the others and is refused by name when misspelt; a native
    runtime without a runner module is refused by name, not with a traceback."""
    monkeypatch.setitem(runtimes.RUNTIMES, "gl-again", runtimes.Runtime(
        "gl-again", ("es300",), False, False, "the GL runner a second time", ".runners.gl"))
    assert "gl-again" in runtimes.for_language("es300") and "gl-again" not in runtimes.for_language("wgsl")
    shader = tmp_path / "invert.hlsl"
    shader.write_text(INVERT)
    base = ["matrix", "--shader", str(shader), "--entry", "PSMain", "--target", "es300",
            "--input", f"Src={_image(tmp_path / 'src.png')}", "--uniform", "Gain=1"]
    run = tmp_path / "run"
    assert cli.main([*base, "--runtime", "gl", "--runtime", "gl-again", "--out", str(run)]) == 0
    recs = _records(run)
    assert recs["invert.default.es300@gl-again"]["runtime"] == "gl-again"
    assert {r["status"] for r in recs.values()} == {"pass"} and len(recs) == 2
    typo = lutao(*base, "--runtime", "gl-agian", "--out", str(tmp_path / "typo"))
    assert typo.returncode == 2 and "gl-agian" in typo.stderr and "Traceback" not in typo.stderr, typo.stderr
    with pytest.raises(LutaoError) as e:
        runtimes.get("gl-agian")
    assert "gl-again" in str(e.value)                                 # the message lists the new one
    monkeypatch.setitem(runtimes.RUNTIMES, "bare", runtimes.Runtime("bare", ("es300",), False, False, "no runner"))
    assert cli.main([*base, "--runtime", "bare", "--out", str(tmp_path / "bare")]) == 2


# --- an engine -------------------------------------------------------------------------------------

def _plain_engine() -> types.ModuleType:
    """An engine generator as harness/export/<engine>.py writes one: build(bundle, variant)."""
    from harness.export import bundle
    mod = types.ModuleType("plaingl")

    def build(b: bundle.Bundle, v) -> None:
        bundle.add_programs(b, "es300", [b.ssao, *bundle.COMPANIONS])
        bundle.add_lut(b, v.samples, v.noise_size)
        bundle.add_noise(b)
        b.add("contract.json", bundle.contract_json(b))
        b.add("README.md", f"# lutao AO ({b.ssao}) for plain GLES 3\n\nUpload contract.json's programs.\n")
    mod.build = build  # type: ignore[attr-defined]
    return mod


def test_an_engine_is_one_generator_module(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """A generator registered in harness/export's ENGINES exports a bundle whose contract lists
    programs that are in it byte for byte as lutao built them; a misspelt engine lists it."""
    from harness import assets
    from harness.export import ENGINES, bundle, export
    monkeypatch.setitem(ENGINES, "plaingl", _plain_engine())
    out = tmp_path / "bundle"
    assert cli.main(["export", "--engine", "plaingl", "--out", str(out)]) == 0
    contract = json.loads((out / "contract.json").read_text())
    assert contract["engine"] == "plaingl" and contract["ssao"] == "hbao.d8"     # the measured default
    assert {"hbao.d8.es300", "ssao_blur.default.es300", "gbuffer_encode.from_depth.es300"} <= set(contract["programs"])
    for prog in contract["programs"].values():
        for st in prog["stages"].values():
            shipped = (out / st["file"]).read_bytes()
            assert shipped == (assets.ROOT / "glsl_es" / Path(st["file"]).name).read_bytes(), st["file"]
    assert (out / "noise.bin").stat().st_size == 16 * 16 * 3
    assert "plaingl" in (out / bundle.MARKER).read_text()
    with pytest.raises(LutaoError) as e:
        export("plaingI", "hbao.d8", tmp_path / "typo")
    assert "plaingl" in str(e.value) and not (tmp_path / "typo").exists()


# --- a peer ----------------------------------------------------------------------------------------

def _js_kinds() -> set[str]:
    """The peer kinds harness/peers/web/peers.js draws: each `entry.kind === '<name>'` branch."""
    js = (REPO_ROOT / "harness" / "peers" / "web" / "peers.js").read_text()
    return set(re.findall(r"entry\.kind === '([\w-]+)'", js))


NEW_PEER = """
[[peer]]
name = "three-ssao-wide"
engine = "three"
package = "three"
doc = "three.js SSAOPass with twice the scene's radius"
display = "SSAOPass.OUTPUT.Blur: the blurred AO alone"
denoise = "its own 4x4 blur"
matched = { kernelRadius = "2 * R" }
mapping = "kernelRadius: world units"
"""


def test_a_peer_is_one_record_its_name_and_one_branch(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """A [[peer]] in harness/peers/peers.toml: refused until its name is in schema/peers.schema.json,
    then listed in both its settings with the matched formula evaluated on the scene; drawing it
    needs its branch in peers.js (every committed peer has one, the new one not yet)."""
    from harness import scenes, tomlfile
    from harness.peers import run as peers
    assert {p["name"] for p in peers.config()["peer"]} <= _js_kinds()     # the committed peers are drawn
    toml = tmp_path / "peers.toml"
    toml.write_text(peers.PEERS_FILE.read_text() + NEW_PEER)
    schema = tmp_path / "schema"
    shutil.copytree(tomlfile.SCHEMA_DIR, schema)
    monkeypatch.setattr(peers, "PEERS_FILE", toml)
    monkeypatch.setattr(tomlfile, "SCHEMA_DIR", schema)
    peers.config.cache_clear()
    tomlfile._validator.cache_clear()
    try:
        with pytest.raises(LutaoError) as e:
            peers.config()
        assert "peers.schema.json" in str(e.value) and "three-ssao-wide" in str(e.value)
        s = json.loads((schema / "peers.schema.json").read_text())
        s["properties"]["peer"]["items"]["properties"]["name"]["enum"].append("three-ssao-wide")
        (schema / "peers.schema.json").write_text(json.dumps(s))
        tomlfile._validator.cache_clear()
        scene = scenes.load("crease")
        got = {e.name: e for e in peers.entries(scene, 320, 180, engines=("three",))}
        assert "three-ssao-wide (defaults)" in got
        assert dict(got["three-ssao-wide (matched)"].settings) == {"kernelRadius": pytest.approx(2 * scene.radius)}
        assert "three-ssao-wide" not in _js_kinds()                   # the recipe's last step is still to do
    finally:
        peers.config.cache_clear()
        tomlfile._validator.cache_clear()


# --- a reference model for a catalog shader, and the catalog shader itself --------------------------

def _catalog_copy(tmp_path: Path) -> Path:
    src = tmp_path / "hlsl_src"        # named as the repository's folder: each program's header names it
    shutil.copytree(REPO_ROOT / "hlsl_src", src)
    return src


def test_a_reference_model_is_one_entry_under_its_shaders_name(gl_ok: None, monkeypatch: pytest.MonkeyPatch,
                                                               tmp_path: Path) -> None:
    """A catalog AO shader (here hbao under a new name, in a copy of hlsl_src) and its model in
    harness/reference/models.py: the oracle the matrix judges a cell by is the model registered
    under the shader's name, and the GPU's image agrees with it; the wrong model does not."""
    from harness import cache, programs
    from harness.reference import models
    from harness.stages import inputs, oracle, render
    from harness.toolchain import variants
    src = _catalog_copy(tmp_path)
    shutil.copy(src / "hbao.hlsl", src / "hbao_twin.hlsl")
    table = (src / "variants.toml").read_text()
    start = table.index("[shaders.hbao]\n")
    end = re.compile(r"^\[shaders\.(?!hbao[.\]])", re.M).search(table, start + 1).start()
    twin = table[start:end].replace("hbao.hlsl", "hbao_twin.hlsl").replace("[shaders.hbao", "[shaders.hbao_twin")
    twin = "\n".join(ln for ln in twin.splitlines() if not ln.startswith(("d8", "fast", "half", "lut")))
    (src / "variants.toml").write_text((src / "variants.toml").read_text() + "\n" + twin + "\n")
    out = tmp_path / "build"
    r = lutao("build", "--src", str(src), "--out", str(out), "--variant", "hbao_twin.default",
              "--variant", "fullscreen.default", "--target", "es300")
    assert r.returncode == 0, r.stderr
    variant = variants.load(src / "variants.toml")["hbao_twin"].variants["default"]
    si = inputs.scene_inputs("crease", 96, 96)
    with pytest.raises(ValueError, match="hbao_twin"):
        models.render_variant("hbao_twin", si.reference(), variant.defines, "float32")
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))           # this test's own answers
    img = render.draw(programs.load("hbao_twin", "default", "es300", out), inputs.draw_inputs(si))
    monkeypatch.setitem(models.MODELS, "hbao_twin", models.MODELS["hbao"])
    ref = oracle.reference(variant, si.reference(), None)
    ok = ~ref.ambiguous
    assert float(np.abs(img - ref.image)[ok].mean()) < 1e-6
    monkeypatch.setitem(models.MODELS, "hbao_twin", models.MODELS["ssao_reflect"])
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache2"))
    wrong = oracle.reference(variant, si.reference(), None)
    assert float(np.abs(img - wrong.image).mean()) > 0.01


def test_a_catalog_shader_is_a_source_and_a_table_entry(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    """A shader added to a copy of hlsl_src (its HLSL, with integer defines defaulted by #ifndef, and
    its [shaders.X] table in variants.toml) builds with `lutao build --src COPY --out OUT` for every
    target, with its programs in the manifests; a float define is refused by name."""
    src = _catalog_copy(tmp_path)
    (src / "ao_invert.hlsl").write_text("""// Occlusion as white: a catalog shader added by CONTRIBUTING.md's recipe.
#include "fullscreen.hlsli"

#ifndef GAIN
#define GAIN 1
#endif

sampler2D _AOTex;          // AO in r, lutao's order (row 0 = bottom)

float4 main(v2f pixel) : SV_Target
{
    float occ = saturate((1.0 - tex2D(_AOTex, pixel.scrPos.xy).r) * GAIN);
    return float4(occ, occ, occ, 1.0);
}
""")
    table = """
[shaders.ao_invert]
source = "ao_invert.hlsl"
stage = "frag"
[shaders.ao_invert.textures]
_AOTex = { filter = "nearest", wrap = "clamp", mips = false, colour_space = "linear", format = "rgba8" }
[shaders.ao_invert.variants]
default = { doc = "occlusion as white" }
x2 = { defines = { GAIN = 2 }, doc = "twice the occlusion" }
"""
    vt = (src / "variants.toml").read_text()
    (src / "variants.toml").write_text(vt + table)
    out = tmp_path / "out"
    r = lutao("build", "--src", str(src), "--out", str(out), "--variant", "ao_invert.default",
              "--variant", "ao_invert.x2", "--variant", "fullscreen.default")
    assert r.returncode == 0, r.stderr
    names = {p.name for p in out.rglob("*") if p.is_file()}
    assert {"ao_invert.es100.frag", "ao_invert.x2.es300.frag", "ao_invert.es300-naga.frag", "ao_invert.wgsl",
            "ao_invert.x2.wgsl"} <= names
    gl = json.loads((out / "glsl_es" / "manifest.json").read_text())
    assert gl["stages"]["ao_invert.x2.es300.frag"]["defines"] == {"GAIN": 2}
    assert "ao_invert.x2.es300" in gl["programs"]
    assert "GAIN 2" in (out / "glsl_es" / "ao_invert.x2.es300.frag").read_text() or \
        "2.0" in (out / "glsl_es" / "ao_invert.x2.es300.frag").read_text()
    (src / "ao_invert.hlsl").write_text((src / "ao_invert.hlsl").read_text().replace("#define GAIN 1", "#define GAIN 1.0"))
    bad = lutao("build", "--src", str(src), "--out", str(tmp_path / "bad"), "--variant", "ao_invert.x2")
    assert bad.returncode == 2 and "GAIN" in bad.stderr and "variants.toml" in bad.stderr, bad.stderr
    assert not (tmp_path / "bad").exists()


# --- a user's model, by entry point ------------------------------------------------------------------

MODEL = '''import numpy as np


def invert(inputs, uniforms, width, height, defines):
    return 1.0 - inputs["Src"][..., :3] * uniforms["Gain"][0]


def invert_off(inputs, uniforms, width, height, defines):
    return invert(inputs, uniforms, width, height, defines) * 0.98
'''


def test_a_users_model_is_found_by_its_entry_point_name(gl_ok: None, tmp_path: Path) -> None:
    """A model in the user's own distribution, registered under the entry-point group lutao.models
    (here a dist-info folder on PYTHONPATH, as `pip install` leaves one), is found by name by
    `lutao matrix --model NAME`; the same shader against a model 2% off fails."""
    site = tmp_path / "site"
    dist = site / "myfx_models-1.0.dist-info"
    dist.mkdir(parents=True)
    (site / "myfx_models.py").write_text(MODEL)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: myfx-models\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[lutao.models]\ninvert = myfx_models:invert\n"
                                           "invert-off = myfx_models:invert_off\n")
    env = os.environ.copy()
    env["PYTHONPATH"] = os.pathsep.join([str(site), str(REPO_ROOT), env.get("PYTHONPATH", "")])
    shader = tmp_path / "invert.hlsl"
    shader.write_text(INVERT)
    base = ["matrix", "--shader", str(shader), "--entry", "PSMain", "--target", "es300", "--runtime", "gl",
            "--input", f"Src={_image(tmp_path / 'src.png')}", "--sampler", "PointClamp=nearest", "--uniform", "Gain=1"]
    ok = lutao(*base, "--model", "invert", "--out", str(tmp_path / "ok"), env=env)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert {r["checks"]["model"]["verdict"] for r in _records(tmp_path / "ok").values()} == {"pass"}
    off = lutao(*base, "--model", "invert-off", "--out", str(tmp_path / "off"), env=env)
    assert off.returncode == 1, off.stdout + off.stderr
    assert {r["checks"]["model"]["verdict"] for r in _records(tmp_path / "off").values()} == {"fail"}
