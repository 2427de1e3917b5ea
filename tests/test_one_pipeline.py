"""One compile pipeline (issue 30, item 1): lutao's catalog, a user's [[shader]] package and one
--shader file are jobs of the same pipeline (one cache, one pool, failures as data, one writer, one
manifest version and schema), and the language registry is what the build asks about a target."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import jsonschema
import pytest

from harness import cache, languages, targets
from harness.errors import CompileError, LutaoError
from harness.toolchain import build, compiler, contract, package, variants
from harness.toolchain.jobs import Failure, Job, Output

GAIN = """#include "common.hlsli"
Texture2D Source; SamplerState S;
float4 PSMain(float4 p : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{ return Source.Sample(S, uv) * GAIN; }
"""
BROKEN = "float4 PSMain(float4 p : SV_Position) : SV_Target { return undefined_thing; }\n"
TOML = """[package]
name = "pipeline"
targets = ["es300", "wgsl"]
[[shader]]
name = "gain"
source = "gain.hlsl"
entry = "PSMain"
stage = "frag"
[[shader]]
name = "broken"
source = "broken.hlsl"
entry = "PSMain"
stage = "frag"
"""


def _package(tmp: Path, broken: bool = False) -> Path:
    d = tmp / "pkg"
    d.mkdir(exist_ok=True)
    (d / "gain.hlsl").write_text(GAIN)
    (d / "common.hlsli").write_text("#define GAIN 2.0\n")
    (d / "broken.hlsl").write_text(BROKEN)
    (d / package.FILE).write_text(TOML if broken else TOML[:TOML.index("[[shader]]\nname = \"broken\"")])
    return d


@pytest.fixture
def own_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """This test's own build cache: nothing another test or a developer's run left is seen."""
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_a_package_is_served_by_the_same_build_cache_and_an_include_edit_misses(tmp_path: Path, own_cache: Path) -> None:
    d = _package(tmp_path)
    shaders, _ = package.load(d)
    first = build.build_package(shaders, tmp_path / "a", package="pipeline")
    again = build.build_package(shaders, tmp_path / "b", package="pipeline")
    assert (first.cached, again.cached) == (0, 2)
    for rel in ("glsl_es/gain.es300.frag", "wgsl/gain.wgsl", "glsl_es/manifest.json", "wgsl/manifest.json"):
        assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes(), rel
    (d / "common.hlsli").write_text("#define GAIN 3.0\n")        # the include, not the source
    edited = build.build_package(shaders, tmp_path / "c", package="pipeline")
    assert edited.cached == 0 and "3.0" in (tmp_path / "c" / "glsl_es" / "gain.es300.frag").read_text()
    assert build.build_package(shaders, tmp_path / "d", package="pipeline", use_cache=False).cached == 0


def test_a_failure_is_data_and_keep_going_writes_the_rest_of_a_package(tmp_path: Path, own_cache: Path) -> None:
    d = _package(tmp_path, broken=True)
    shaders, _ = package.load(d)
    with pytest.raises(CompileError, match="nothing was written") as e:
        build.build_package(shaders, tmp_path / "stop", package="pipeline")
    assert "broken.default.es300, broken.default.wgsl: " in str(e.value) and not (tmp_path / "stop").exists()
    res = build.build_package(shaders, tmp_path / "go", keep_going=True, package="pipeline")
    # The front end failing one shader fails its targets only; the other shader is written.
    assert set(res.failures) == {"broken.default.es300", "broken.default.wgsl"}
    assert (tmp_path / "go" / "glsl_es" / "gain.es300.frag").is_file()
    assert "undefined_thing" in (tmp_path / "go" / "wgsl" / "broken.wgsl.error.txt").read_text()
    man = json.loads((tmp_path / "go" / "wgsl" / "manifest.json").read_text())
    assert list(man["failed"]) == ["broken.default.wgsl"] and list(man["stages"]) == ["gain.wgsl"]
    # compile_variant itself raises nothing: the outcome of every job is an Output or a Failure.
    s = shaders["broken"]
    out, deps = compiler.compile_variant([Job(s, s.variants["default"], "es300")])
    assert [type(r) for r in out] == [Failure] and deps == {}
    g = shaders["gain"]
    out, deps = compiler.compile_variant([Job(g, g.variants["default"], "es300")])
    assert [type(r) for r in out] == [Output] and any(p.endswith("common.hlsli") for p in deps)


def _errors(doc: dict) -> list[str]:
    schema = json.loads(contract.SCHEMA_FILE.read_text())
    return [e.message for e in jsonschema.Draft202012Validator(schema).iter_errors(doc)]


def test_every_way_in_writes_one_manifest_version_that_one_schema_checks(tmp_path: Path, own_cache: Path) -> None:
    d = _package(tmp_path)
    shaders, _ = package.load(d)
    build.build_package(shaders, tmp_path / "pkg_out", package="pipeline")
    one = variants.single_file(d / "gain.hlsl", "PSMain", "frag", {}, ["es300", "wgsl"])
    build.build_package(one, tmp_path / "one_out")
    lutao_own = build.build(tmp_path / "own_out", ["wgsl"], ["fullscreen.default", "ssao_blur.default"])
    docs = {p: json.loads(p.read_text()) for p in [*tmp_path.glob("*_out/*/manifest.json")]}
    assert len(docs) == 5 and lutao_own.written
    for p, doc in docs.items():
        assert doc["manifest_version"] == contract.MANIFEST_VERSION and not _errors(doc), (p, _errors(doc))
    user = json.loads((tmp_path / "pkg_out" / "wgsl" / "manifest.json").read_text())
    # Known bad manifests: an old version, a block size wgpu refuses, no `failed`, lutao's `programs`.
    bad = [dict(user, manifest_version=1), {k: v for k, v in user.items() if k != "failed"},
           dict(user, programs={"x": {}})]
    glsl = json.loads((tmp_path / "pkg_out" / "glsl_es" / "manifest.json").read_text())
    glsl["stages"]["gain.es300.frag"]["uniform_blocks"] = [{"block": "P", "members": [], "size": 28}]
    for doc in [*bad, glsl]:
        assert _errors(doc), doc.get("manifest_version")


def test_a_language_record_without_a_generator_is_a_clean_failure_of_its_target(tmp_path: Path, own_cache: Path,
                                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """A new language registered (as a contributor would start one) before its back end exists:
    the build of its target fails by name, as data; the other targets build."""
    fake = dataclasses.replace(languages.get("es300"), name="metal", title="MSL (Metal)")
    monkeypatch.setitem(languages.LANGUAGES, "metal", fake)
    monkeypatch.setitem(targets.TARGETS, "msl", dataclasses.replace(targets.get("es300"), name="msl", language="metal"))
    d = _package(tmp_path)
    one = variants.single_file(d / "gain.hlsl", "PSMain", "frag", {}, ["msl", "es300"])
    res = build.build_package(one, tmp_path / "b", keep_going=True)
    assert "no generator writes metal with spirv-cross" in res.failures["msl"], res.failures
    assert (tmp_path / "b" / "glsl_es" / "gain.es300.frag").is_file()


def test_the_language_record_is_what_validation_asks(tmp_path: Path, own_cache: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """Appendix A's limits are checked because the es100 record says so: a loop to a uniform count
    is refused in lutao's words; a record without Appendix A lets it through to glslang and builds
    (so the if-chain on the name is gone, and the record is what is read)."""
    loop = ("cbuffer P { int N; };\nfloat4 PSMain(float4 p : SV_Position) : SV_Target\n"
            "{ float s = 0; for (int i = 0; i < N; i++) { s += 0.1; } return float4(s, 0, 0, 1); }\n")
    f = tmp_path / "loop.hlsl"
    f.write_text(loop)
    one = variants.single_file(f, "PSMain", "frag", {}, ["es100"])
    with pytest.raises(CompileError, match=r"GLSL ES 1\.00 \(GLES2, WebGL 1\) has no loops whose trip count"):
        build.build_package(one, tmp_path / "a")
    # The advice given is one that builds: a constant bound with each step masked.
    f.write_text(loop.replace("i < N; i++) { s += 0.1; }", "i < 16; i++) { s += (i < N) ? 0.1 : 0.0; }"))
    assert build.build_package(one, tmp_path / "masked").stages
    f.write_text(loop)
    monkeypatch.setitem(languages.LANGUAGES, "es100", dataclasses.replace(languages.get("es100"), appendix_a=False))
    assert build.build_package(one, tmp_path / "b", use_cache=False).stages


def test_two_jobs_that_would_write_one_file_are_refused_before_compiling(tmp_path: Path) -> None:
    d = _package(tmp_path)
    shaders, _ = package.load(d)
    g = shaders["gain"]
    # The same shader listed twice (as a merged package could): both jobs would be glsl_es/gain.es300.frag.
    twice = [Job(g, g.variants["default"], "es300"), Job(g, g.variants["default"], "es300")]
    with pytest.raises(LutaoError, match=r"two outputs would be .*gain\.es300\.frag"):
        build._unique(twice)


def test_a_program_that_writes_depth_agrees_with_wgpu_and_a_wrong_binding_still_fails(tmp_path: Path, own_cache: Path,
                                                                                      wgpu_ok: None) -> None:
    """SV_Depth makes WGSL's frag_depth, which wgpu takes only in a pipeline with a depth attachment:
    the drivers' check builds it so (glslang's dx10 sampling tests disagreed before), and a manifest
    binding moved by one still fails it."""
    from harness.toolchain import driver_check
    f = tmp_path / "depth.hlsl"
    f.write_text("Texture2D T; SamplerState S;\nstruct O { float4 c : SV_Target; float d : SV_Depth; };\n"
                 "O main(float4 p : SV_Position, float2 uv : TEXCOORD0) { O o; o.c = T.Sample(S, uv); o.d = o.c.r; return o; }\n")
    one = variants.single_file(f, "main", "frag", {}, ["wgsl"])
    build.build_package(one, tmp_path / "b")
    assert driver_check.check(tmp_path / "b") == []
    mp = tmp_path / "b" / "wgsl" / "manifest.json"
    man = json.loads(mp.read_text())
    next(b for b in man["stages"]["depth.wgsl"]["bindings"] if b["kind"] == "texture")["binding"] += 1
    mp.write_text(json.dumps(man))
    assert driver_check.check(tmp_path / "b"), "a binding moved by one passed the drivers' check"


NESTED = """struct Light { float4 colour; float4x4 toLight; };
cbuffer Scene { Light key; float4 ambient; };
struct I { float4 p : SV_Position; float4 w : TEXCOORD1; };
float4 main(I i) : SV_Target { return mul(key.toLight, key.colour) * i.w + ambient; }
"""
STORAGE = """struct Tap { float2 offset; float weight; };
StructuredBuffer<Tap> Taps;
RWTexture2D<float> Counts;
float4 main(float4 p : SV_Position) : SV_Target
{ Tap t = Taps[0]; Counts[uint2(p.xy)] = t.weight; return float4(t.offset, t.weight, 1); }
"""


@pytest.mark.parametrize(("source", "target", "plant"), [
    (NESTED, "es300", "drop a nested member"), (NESTED, "es100", "drop a nested member"),
    (STORAGE, "wgsl", "storage buffer written"), (STORAGE, "wgsl", "storage texture format")])
def test_nested_structs_and_storage_agree_with_the_drivers(
        tmp_path: Path, own_cache: Path, gl_ok: None, wgpu_ok: None, source: str, target: str, plant: str) -> None:
    """A struct inside a cbuffer is reflected member by member (`_Scene.key.toLight`, as GL reports
    it; the drivers' check feeds the varyings from the vertex attribute, so a linker that propagates
    constants does not fold the uniforms away and report none), a storage buffer and a storage texture make wgpu's bind
    group layout; a manifest that misses or misstates one of them fails the drivers' check."""
    from harness.toolchain import driver_check
    f = tmp_path / "s.hlsl"
    f.write_text(source)
    build.build_package(variants.single_file(f, "main", "frag", {}, [target]), tmp_path / "b")
    assert driver_check.check(tmp_path / "b") == []
    folder = targets.get(target).folder
    mp = tmp_path / "b" / folder / "manifest.json"
    man = json.loads(mp.read_text())
    st = next(iter(man["stages"].values()))
    if plant == "drop a nested member":
        assert {"key.toLight", "key.colour", "ambient"} <= {u["member"] for u in st["uniforms"]}
        st["uniforms"] = [u for u in st["uniforms"] if u["member"] != "key.toLight"]
    elif plant == "storage buffer written":
        next(b for b in st["bindings"] if b["kind"] == "storage_buffer")["access"] = "read_write"
    else:
        b = next(b for b in st["bindings"] if b["kind"] == "storage_texture")
        b["type"] = b["type"].replace("r32float", "rgba8unorm")
    mp.write_text(json.dumps(man))
    assert driver_check.check(tmp_path / "b"), plant


LIT = """struct Light { float4 colour; float4x4 toLight; };
cbuffer Scene { Light key; float4 ambient; };
float4 main(float4 p : SV_Position) : SV_Target
{ return key.colour * 0.5 + ambient + 0.01 * mul(key.toLight, float4(1, 2, 3, 1)); }
"""


def test_a_struct_in_a_cbuffer_is_set_by_member_path_and_matches_numpy_on_every_target(
        tmp_path: Path, own_cache: Path, gl_ok: None, wgpu_ok: None) -> None:
    """`--uniform key.toLight=...` (or the target's longer `_Scene.key.toLight`) sets a struct's
    member on every target: GL by name, WebGPU at the flattened offset (16 past the struct's start),
    and the image is NumPy's. A golden with the matrix transposed fails every target."""
    import numpy as np
    import OpenImageIO as oiio

    from .conftest import lutao
    f = tmp_path / "lit.hlsl"
    f.write_text(LIT)
    colour, ambient = np.array([0.2, 0.4, 0.6, 1.0]), np.array([0.1, 0.0, 0.05, 0.0])
    m = np.arange(16, dtype=float).reshape(4, 4) / 10 - 0.5            # not symmetric
    want = colour * 0.5 + ambient + 0.01 * (m @ np.array([1, 2, 3, 1]))
    gold, wrong = tmp_path / "gold.exr", tmp_path / "transposed.exr"
    for path, v in ((gold, want), (wrong, colour * 0.5 + ambient + 0.01 * (m.T @ np.array([1, 2, 3, 1])))):
        assert oiio.ImageBuf(np.ascontiguousarray(np.broadcast_to(v, (8, 8, 4)).astype(np.float32))).write(str(path))
    args = ["matrix", "--shader", str(f), "--size", "8x8", "--runtime", "gl", "--runtime", "wgpu",
            "--uniform", "key.colour=" + ",".join(map(str, colour)), "--uniform", "_Scene.ambient=" + ",".join(map(str, ambient)),
            "--uniform", "key.toLight=" + ",".join(map(str, m.ravel()))]
    def verdicts(out: Path) -> dict[str, str]:
        recs = json.loads((out / "results.json").read_text())["records"]
        return {r["key"]: r["checks"]["expect"]["verdict"] for r in recs}
    ok = lutao(*args, "--expect", str(gold), "--out", str(tmp_path / "ok"))
    assert ok.returncode == 0, ok.stdout + ok.stderr
    # A constant image is a warning of its own (it cannot show a bug); the golden judges it.
    assert set(verdicts(tmp_path / "ok").values()) == {"pass"} and len(verdicts(tmp_path / "ok")) == 5, ok.stdout
    bad = lutao(*args, "--expect", str(wrong), "--out", str(tmp_path / "bad"))
    assert bad.returncode == 1 and set(verdicts(tmp_path / "bad").values()) == {"fail"}, bad.stdout


PAIR = """cbuffer PerObject { float4x4 WorldViewProj; };
Texture2D Diffuse; SamplerState DiffuseSampler;
struct VSOut { float4 pos : SV_Position; float2 uv : TEXCOORD0; };
VSOut VSMain(float3 position : POSITION, float2 uv : TEXCOORD0)
{ VSOut o; o.pos = mul(WorldViewProj, float4(position, 1.0)); o.uv = uv; return o; }
float4 PSMain(VSOut i) : SV_Target { return Diffuse.Sample(DiffuseSampler, i.uv); }
"""


def test_a_one_file_pair_whose_cbuffer_only_the_vertex_stage_reads_makes_a_webgpu_pipeline(
        tmp_path: Path, own_cache: Path, gl_ok: None, wgpu_ok: None) -> None:
    """Each stage of a VSMain/PSMain file is compiled alone, so glslang numbers its bindings alone:
    the vertex stage's cbuffer came out at binding 0, where the fragment stage has its texture, and
    wgpu made no pipeline. Its blocks are now its own (as a two-file pair's); the pair links."""
    from harness.toolchain import driver_check
    d = tmp_path / "pkg"
    d.mkdir()
    (d / "mesh.hlsl").write_text(PAIR)
    (d / package.FILE).write_text('[package]\nname = "pair"\ntargets = ["es300", "wgsl"]\n'
                                  '[[shader]]\nname = "vs"\nsource = "mesh.hlsl"\nentry = "VSMain"\nstage = "vert"\n'
                                  '[[shader]]\nname = "ps"\nsource = "mesh.hlsl"\nentry = "PSMain"\nstage = "frag"\n'
                                  '[shader.variants]\ndefault = { defines = {} }\nhot = { defines = { HOT = 1 } }\n')
    shaders, _ = package.load(d)
    build.build_package(shaders, tmp_path / "b", package="pair")
    assert driver_check.check(tmp_path / "b") == []
    # The fragment variant the vertex stage lacks is drawn with the vertex stage's default.
    stages = json.loads((tmp_path / "b" / "wgsl" / "manifest.json").read_text())["stages"]
    assert driver_check.pair_of(stages["ps.hot.wgsl"], stages) == "vs.wgsl"


def test_a_fraction_for_an_int_is_refused_and_a_rerun_draws_only_what_it_built(tmp_path: Path, gl_ok: None,
                                                                                wgpu_ok: None) -> None:
    """`--uniform Taps=4.5` for an int was cut to 4 on upload while results.json said 4.5; and a
    --force rerun for fewer targets drew the earlier run's other targets again from its build."""
    from .conftest import lutao
    f = tmp_path / "taps.hlsl"
    f.write_text("Texture2D T; SamplerState S;\ncbuffer P { int Taps; };\n"
                 "float4 main(float4 p : SV_Position, float2 uv : TEXCOORD0) : SV_Target\n"
                 "{ float4 s = 0; for (int i = 0; i < 8; i++) { s += (i < Taps) ? T.Sample(S, uv + i * 0.01) : 0; } return s / 8; }\n")
    img = tmp_path / "in.exr"
    import numpy as np
    import OpenImageIO as oiio
    assert oiio.ImageBuf(np.random.default_rng(3).random((16, 16, 4)).astype(np.float32)).write(str(img))
    base = ["matrix", "--shader", str(f), "--input", f"T={img}", "--runtime", "gl", "--runtime", "wgpu"]
    frac = lutao(*base, "--uniform", "Taps=4.5", "--out", str(tmp_path / "frac"))
    assert frac.returncode == 2 and "give whole numbers" in frac.stderr, frac.stderr
    first = lutao(*base, "--uniform", "Taps=4", "--out", str(tmp_path / "run"))
    assert first.returncode == 0 and "taps.default.wgsl" in first.stdout, first.stdout + first.stderr
    again = lutao(*base, "--uniform", "Taps=4", "--target", "es300", "--target", "es300-naga", "--force",
                  "--out", str(tmp_path / "run"))
    keys = {r["key"] for r in json.loads((tmp_path / "run" / "results.json").read_text())["records"]}
    assert keys == {"taps.default.es300", "taps.default.es300-naga"}, (keys, again.stdout)


def test_keep_going_serves_lutaos_catalog_too(tmp_path: Path, own_cache: Path) -> None:
    """A catalog in lutao's form (a copy of hlsl_src with one shader broken) stops, writing nothing,
    or with --keep-going writes what builds with the broken one's error beside it, exit 4."""
    import shutil

    from harness import assets

    from .conftest import lutao
    src = tmp_path / "src"
    shutil.copytree(assets.path("hlsl_src"), src)
    blur = src / "ssao_blur.hlsl"
    blur.write_text(blur.read_text().replace("return", "retrun", 1))
    sel = ["--target", "wgsl", "--variant", "ssao_blur.default", "--variant", "fullscreen.default"]
    stop = lutao("build", "--src", str(src), *sel, "--out", str(tmp_path / "stop"))
    assert stop.returncode == 4 and "nothing was written" in stop.stderr and not (tmp_path / "stop").exists()
    go = lutao("build", "--src", str(src), *sel, "--keep-going", "--out", str(tmp_path / "go"))
    assert go.returncode == 4 and "ssao_blur.default.wgsl failed" in go.stderr, go.stdout + go.stderr
    assert (tmp_path / "go" / "wgsl" / "fullscreen.wgsl").is_file()
    assert "retrun" in (tmp_path / "go" / "wgsl" / "ssao_blur.wgsl.error.txt").read_text()
    assert "Traceback" not in go.stderr


def test_a_write_only_rwtexture_of_four_channels_makes_a_webgpu_pipeline(tmp_path: Path, own_cache: Path,
                                                                         wgpu_ok: None) -> None:
    """glslang marks no storage image NonReadable, so naga declared a write-only RWTexture2D<float4>
    `read_write`, which WebGPU has for r32 formats only (glslang's hlsl.rw.swizzle.frag). lutao marks
    the images a module never reads; naga writes `write`; one that is also read stays read_write."""
    from harness.toolchain import driver_check
    f = tmp_path / "w.hlsl"
    f.write_text("RWTexture2D<float4> Out;\nfloat4 main(float4 p : SV_Position) : SV_Target\n"
                 "{ Out[uint2(p.xy)] = float4(1, 2, 3, 4); return p; }\n")
    build.build_package(variants.single_file(f, "main", "frag", {}, ["wgsl"]), tmp_path / "b")
    assert "texture_storage_2d<rgba32float,write>" in (tmp_path / "b" / "wgsl" / "w.wgsl").read_text()
    assert driver_check.check(tmp_path / "b") == []
    f.write_text(f.read_text().replace("= float4(1, 2, 3, 4);", "+= float4(1, 2, 3, 4);"))      # read too
    res = build.build_package(variants.single_file(f, "main", "frag", {}, ["wgsl"]), tmp_path / "c", keep_going=True)
    assert "read-write RW textures of more than one 32-bit channel" in res.failures["wgsl"]
