"""The static precision rule (issue 30, item 6: "a precision qualifier lower than the package's
policy is found statically in the emitted code"; "highp accumulators changed to mediump pass").

Every driver here ignores mediump, so a highp accumulator demoted to mediump draws the same image
and no image comparison can fail it; the rule reads the text. A user's 9-tap blur with a float
accumulator is built, ONE target's emitted file is edited (the accumulator to mediump or lowp, a
`highp` dropped under a mediump default, a default statement changed) and `lutao matrix --programs`
fails that program, and only it, with the file, line, declaration and policy; the unedited build and
a shader that declares min16float (SPIRV-Cross's legitimate mediump) pass."""

from __future__ import annotations

import hashlib
import json
import re
import shutil
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from harness.toolchain import precision

from .conftest import lutao

W, H = 64, 48

BLUR9 = """// A 9-tap separable Gaussian blur, engine style: weights in a static array, a float accumulator.
Texture2D _MainTex;
SamplerState sampler_MainTex;
cbuffer BlurParams { float4 _TexelSize; float2 _Direction; float _Strength; };
static const float Weights[5] = { 0.2270270270, 0.1945945946, 0.1216216216, 0.0540540541, 0.0162162162 };
struct V2F { float4 pos : SV_Position; float2 uv : TEXCOORD0; };
float4 Frag(V2F i) : SV_Target
{
    float2 stepUV = _Direction * _TexelSize.xy;
    float4 acc = _MainTex.Sample(sampler_MainTex, i.uv) * Weights[0];
    for (int k = 1; k < 5; ++k)
    {
        float2 o = stepUV * float(k);
        acc += _MainTex.Sample(sampler_MainTex, i.uv + o) * Weights[k];
        acc += _MainTex.Sample(sampler_MainTex, i.uv - o) * Weights[k];
    }
    float4 src = _MainTex.Sample(sampler_MainTex, i.uv);
    return float4(lerp(src.rgb, acc.rgb, _Strength), acc.a);
}
"""

GRADE16 = """// A colour grade written with min16float, as mobile engines do: half precision on purpose.
Texture2D _MainTex;
SamplerState sampler_MainTex;
cbuffer GradeParams { float4 _Lift; float4 _Gain; float _Saturation; };
struct V2F { float4 pos : SV_Position; float2 uv : TEXCOORD0; };
float4 Frag(V2F i) : SV_Target
{
    min16float4 c = (min16float4)_MainTex.Sample(sampler_MainTex, i.uv);
    min16float luma = dot(c.rgb, min16float3(0.2126, 0.7152, 0.0722));
    min16float3 g = lerp(min16float3(luma, luma, luma), c.rgb, (min16float)_Saturation);
    g = g * (min16float3)_Gain.rgb + (min16float3)_Lift.rgb;
    return float4(g, c.a);
}
"""

BLUR_ARGS = ["--uniform", f"_TexelSize={1 / W!r},{1 / H!r},{W},{H}", "--uniform", "_Direction=1,0",
             "--uniform", "_Strength=1"]
GRADE_ARGS = ["--uniform", "_Lift=0.02,0.01,0,0", "--uniform", "_Gain=1.1,1,0.9,1", "--uniform", "_Saturation=0.8"]


def _build(root: Path, name: str, source: str) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / f"{name}.hlsl").write_text(source)
    out = root / "build"
    r = lutao("build", "--shader", str(root / f"{name}.hlsl"), "--entry", "Frag", "--out", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    return out


@pytest.fixture(scope="module")
def builds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("precision")
    rng = np.random.default_rng(30)
    y, x = np.mgrid[0:H, 0:W]
    hdr = np.stack([x / W * 2.0, y / H * 1.5, 0.5 + 0.5 * np.sin(x * 0.3) * np.cos(y * 0.2), np.ones((H, W))], -1)
    hdr[..., :3] += rng.uniform(0, 0.5, (H, W, 3))
    assert oiio.ImageBuf(hdr.astype(np.float32)).write(str(root / "hdr.exr"), "half")
    return {"blur9": _build(root / "blur9", "blur9", BLUR9), "grade16": _build(root / "grade16", "grade16", GRADE16),
            "image": root / "hdr.exr"}


def _stages(build: Path) -> dict[str, dict]:
    return {f"{d}/{f}": st for d in ("glsl_es", "wgsl")
            for f, st in json.loads((build / d / "manifest.json").read_text())["stages"].items()}


def _matrix(build: Path, image: Path, args: list[str], out: Path, *runtimes: str) -> tuple[int, dict[str, dict], str]:
    r = lutao("matrix", "--programs", str(build), "--input", f"_MainTex={image}", *args, "--out", str(out),
              *[a for rt in runtimes for a in ("--runtime", rt)])
    assert "Traceback" not in r.stderr, r.stderr
    recs = {x["key"]: x for x in json.loads((out / "results.json").read_text())["records"]}
    return r.returncode, recs, r.stdout


# The accumulator each translator writes for BLUR9 (found by its shape, not by SPIRV-Cross's ids):
# es300's loop phi (`highp vec4 _59;`), es100's unrolled sum (`highp vec4 _111 = ((...texture2D`),
# es300-naga's phi (`vec4 phi_59_ = vec4(0.0);`, unqualified under its `precision highp float;`).
ES300_ACC = r"highp vec4 (_\d+);\n"
ES100_ACC = r"highp vec4 (_\d+) = \(+texture2D"
NAGA_ACC = r"vec4 (phi_\d+_) = vec4\(0\.0\);"


def _edit(path: Path, pattern: str, repl) -> int:
    """Replace the first match of `pattern` in the file; the 1-based line it starts on."""
    text = path.read_text()
    m = re.search(pattern, text)
    assert m, f"{pattern!r} not in {path}"
    path.write_text(text[:m.start()] + repl(m) + text[m.end():])
    return text.count("\n", 0, m.start()) + 1


# name -> (file, pattern, replacement, the precision the demotion has, the target)
PLANTS = {
    "es300_accumulator_mediump": ("blur9.es300.frag", ES300_ACC, lambda m: f"mediump vec4 {m.group(1)};\n",
                                  "mediump", "es300"),
    # Dropping `highp` under SPIRV-Cross's `precision mediump float;` default: mediump by default.
    "es100_accumulator_default": ("blur9.es100.frag", ES100_ACC, lambda m: m.group(0).replace("highp vec4", "vec4"),
                                  "mediump", "es100"),
    # The default statement changed: naga's every unqualified float becomes mediump.
    "naga_default_mediump": ("blur9.es300-naga.frag", r"precision highp float;", lambda m: "precision mediump float;",
                             "mediump", "es300-naga"),
    "naga_accumulator_mediump": ("blur9.es300-naga.frag", NAGA_ACC, lambda m: "mediump " + m.group(0),
                                 "mediump", "es300-naga"),
    "es100_default_lowp": ("blur9.es100.frag", r"precision mediump float;", lambda m: "precision lowp float;",
                           "lowp", "es100"),
    "es300_accumulator_lowp": ("blur9.es300.frag", ES300_ACC, lambda m: f"lowp vec4 {m.group(1)};\n", "lowp", "es300"),
}


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_a_planted_demotion_fails_the_edited_program_only(gl_ok: None, wgpu_ok: None, builds: dict[str, Path],
                                                          tmp_path: Path, plant: str) -> None:
    fname, pattern, repl, prec, target = PLANTS[plant]
    build = tmp_path / "build"
    shutil.copytree(builds["blur9"], build)
    line = _edit(build / "glsl_es" / fname, pattern, repl)
    # One plant on every runtime (the browser's too); the others on lutao's own two, for time.
    runtimes = () if plant == "es300_accumulator_mediump" else ("gl", "wgpu")
    rc, recs, stdout = _matrix(build, builds["image"], BLUR_ARGS, tmp_path / "run", *runtimes)
    assert rc == 1, stdout
    key = f"blur9.default.{target}"
    failed = {k for k, v in recs.items() if v["status"] == "fail"}
    assert failed == {k for k in recs if k.split("@")[0] == key}, {k: (v["status"], v.get("reason")) for k, v in recs.items()}
    assert len(failed) == (1 if runtimes else 2)
    for k in failed:
        c = recs[k]["checks"]["precision"]
        assert c["verdict"] == "fail" and c["policy"] == "highp" and c["edited"] is True
        first = c["demotions"][0]
        assert first["line"] == line and first["precision"] == prec and first["file"] == str(build / "glsl_es" / fname)
        assert recs[k]["reason"].startswith(f"precision: {build / 'glsl_es' / fname}:{line}: `")
        assert "lower than the package's precision policy (highp)" in recs[k]["reason"]
    assert f"{key}: precision:" in stdout
    # The others were judged as before, their precision checked and passed.
    assert all(v["checks"]["precision"]["verdict"] == "pass" for k, v in recs.items() if k not in failed)


def test_the_naga_default_change_names_the_accumulator(gl_ok: None, wgpu_ok: None, builds: dict[str, Path],
                                                       tmp_path: Path) -> None:
    """A changed default statement demotes every unqualified declaration after it: the accumulator is
    among the demotions listed, not only the statement."""
    build = tmp_path / "build"
    shutil.copytree(builds["blur9"], build)
    f = build / "glsl_es" / "blur9.es300-naga.frag"
    acc = re.search(NAGA_ACC, f.read_text())
    assert acc
    _edit(f, r"precision highp float;", lambda m: "precision mediump float;")
    c = precision.check(str(f), f.read_text(), "es300", "highp", _stages(build)["glsl_es/blur9.es300-naga.frag"]
                        ["lowered_precision"], None, "")
    assert c["verdict"] == "fail"
    names = {d["name"] for d in c["demotions"]}
    assert acc.group(1) in names and "_TexelSize" in names and len(names) > 5


def test_the_unedited_build_and_a_min16float_shader_pass(gl_ok: None, wgpu_ok: None, builds: dict[str, Path],
                                                         tmp_path: Path) -> None:
    rc, recs, stdout = _matrix(builds["blur9"], builds["image"], BLUR_ARGS, tmp_path / "blur")
    assert rc == 0, stdout
    assert recs and all(v["status"] == "pass" and v["checks"]["precision"]["verdict"] == "pass" for v in recs.values())
    rc, recs, stdout = _matrix(builds["grade16"], builds["image"], GRADE_ARGS, tmp_path / "grade")
    assert rc == 0, stdout
    assert recs and all(v["status"] == "pass" and v["checks"]["precision"]["verdict"] == "pass" for v in recs.values())
    # min16float is lowered by SPIRV-Cross (unqualified under its mediump default) and recorded as
    # the build's own: the check had something to forgive, and did.
    st = _stages(builds["grade16"])
    lowered = st["glsl_es/grade16.es300.frag"]["lowered_precision"]
    assert any(k.startswith("mediump vec4 ") for k in lowered), lowered
    assert recs["grade16.default.es300"]["checks"]["precision"]["lowered_by_build"] == len(lowered)


def test_the_build_records_only_what_it_lowered(builds: dict[str, Path]) -> None:
    """The record is what the rule reads back: equal to a scan of each file as written, and empty
    where the translator wrote everything highp (naga's GLSL, WGSL)."""
    for build in (builds["blur9"], builds["grade16"]):
        for rel, st in _stages(build).items():
            text = (build / rel).read_text()
            assert st["lowered_precision"] == precision.record(text, st["language"], st["precision_policy"]), rel
            assert st["sha256"] == hashlib.sha256(text.encode()).hexdigest()
            if st["target"] in ("es300-naga", "wgsl", "wgsl-unroll"):
                assert st["lowered_precision"] == [], rel
    # The blur's highp accumulator is not in its record; SPIRV-Cross's default statement is.
    es300 = _stages(builds["blur9"])["glsl_es/blur9.es300.frag"]["lowered_precision"]
    assert "precision mediump float" in es300 and not any(k.startswith("mediump vec4 ") for k in es300)


# The scanner on its own: each construct GLSL ES gives a declaration its precision by.
GLSL = """#version 300 es
precision mediump float;
precision highp int;
#ifdef GL_FRAGMENT_PRECISION_HIGH
#define P highp
#else
#define P mediump
#endif
// mediump float commented_out;
/* lowp vec4 also_commented; */
uniform sampler2D tex;
struct S { highp vec4 a; vec2 b; };
highp float a, b2 = 1.0, c[2];
highp float f(mediump float x, highp vec2 y) { return x; }
vec3 g(void);
P vec4 by_macro;
void main()
{
    float d;
    for (mediump int i = 0; i < 4; i++) { }
    {
        precision lowp float;
        float inner;
    }
    float after;
}
"""


def test_the_scanner_reads_every_way_a_precision_is_given() -> None:
    got = {(x.name, x.precision, x.kind) for x in precision.lowered(GLSL, "es300", "highp")}
    # `highp float a, b2 = 1.0, c[2]`: the qualifier is every declarator's; a struct's members
    # take the default where they have none.
    assert got == {("float", "mediump", "default"), ("tex", "lowp", "declaration"), ("b", "mediump", "declaration"),
                   ("x", "mediump", "parameter"), ("g", "mediump", "return"), ("by_macro", "mediump", "declaration"),
                   ("d", "mediump", "declaration"), ("i", "mediump", "declaration"), ("float", "lowp", "default"),
                   ("inner", "lowp", "declaration"), ("after", "mediump", "declaration")}
    # Under a mediump policy only lowp is lower.
    assert {x.name for x in precision.lowered(GLSL, "es300", "mediump")} == {"tex", "float", "inner"}


def test_a_default_set_in_conditional_branches_is_the_lowest_of_them() -> None:
    text = ("#version 100\n#ifdef GL_FRAGMENT_PRECISION_HIGH\nprecision highp float;\n#else\nprecision mediump float;\n"
            "#endif\nvarying vec2 uv;\nvoid main() { gl_FragColor = vec4(uv, 0.0, 1.0); }\n")
    assert [(x.name, x.precision) for x in precision.lowered(text, "es100", "highp")] == [("float", "mediump"), ("uv", "mediump")]
    only_high = text.replace("#else\nprecision mediump float;\n", "")
    assert precision.lowered(only_high.replace("#ifdef GL_FRAGMENT_PRECISION_HIGH\n", "").replace("#endif\n", ""),
                             "es100", "highp") == []


def test_wgsl_f16_is_lower_than_a_highp_policy() -> None:
    clean = "// f16 in a comment\nvar<private> acc: vec4<f32>;\nfn main() -> @location(0) vec4<f32> { return acc; }\n"
    assert precision.lowered(clean, "wgsl", "highp") == []
    half = ("enable f16;\nvar<private> acc: vec4<f16>;\nfn w(k: f16, j: i32) -> f16 { return k * 0.5h; }\n"
            "fn main() -> @location(0) vec4<f32> {\n    let s = f16(acc.x);\n    return vec4<f32>(acc);\n}\n")
    got = [(x.line, x.kind, x.name) for x in precision.lowered(half, "wgsl", "highp")]
    assert got == [(1, "enable", "f16"), (2, "declaration", "acc"), (3, "return", ""), (3, "parameter", "k"),
                   (5, "declaration", "s")]
    assert precision.lowered(half, "wgsl", "mediump") == []


def test_a_second_lowered_declaration_of_a_recorded_key_is_a_demotion() -> None:
    built = "#version 300 es\nprecision mediump float;\nvoid main() { vec4 t = vec4(1.0); }\n"
    rec = precision.record(built, "es300", "highp")
    assert rec == ["mediump vec4 t", "precision mediump float"]
    assert precision.demotions(built, "es300", "highp", rec) == []
    twice = built.replace("vec4 t = vec4(1.0);", "vec4 t = vec4(1.0); { vec4 t = vec4(2.0); }")
    assert [x.name for x in precision.demotions(twice, "es300", "highp", rec)] == ["t"]


def test_a_manifest_without_the_record_passes_only_the_file_it_wrote() -> None:
    text = "#version 300 es\nprecision mediump float;\nvoid main() { highp vec4 acc = vec4(1.0); }\n"
    sha = hashlib.sha256(text.encode()).hexdigest()
    assert precision.check("f.frag", text, "es300", "highp", None, sha, sha)["verdict"] == "pass"
    edited = text.replace("highp vec4", "mediump vec4")
    c = precision.check("f.frag", edited, "es300", "highp", None, sha, hashlib.sha256(edited.encode()).hexdigest())
    assert c["verdict"] == "fail" and "no record" in str(c["reason"]) and len(c["demotions"]) == 2


def test_a_mediump_policy_forgives_mediump_and_not_lowp(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "blur9.hlsl").write_text(BLUR9)
    (pkg / "lutao.toml").write_text('[package]\nname = "post"\nprecision = "mediump"\n\n[[shader]]\nname = "blur9"\n'
                                    'source = "blur9.hlsl"\nentry = "Frag"\nstage = "frag"\n')
    r = lutao("build", "--src", str(pkg), "--out", str(tmp_path / "b"))
    assert r.returncode == 0, r.stdout + r.stderr
    st = _stages(tmp_path / "b")
    es300 = "glsl_es/" + next(f.split("/")[-1] for f in st if f.endswith(".es300.frag"))
    assert st[es300]["precision_policy"] == "mediump" and st[es300]["lowered_precision"] == []
    text = (tmp_path / "b" / es300).read_text()
    assert "mediump" in text
    # The accumulator is already mediump there (unqualified under the default); a uniform's member
    # lowered to mediump is within the policy, the accumulator at lowp is not.
    mediump = text.replace("highp vec4 _TexelSize;", "mediump vec4 _TexelSize;")
    lowp = re.sub(r"\n(\s*)vec4 (_\d+);", r"\n\1lowp vec4 \2;", text, count=1)
    assert mediump != text and lowp != text
    assert precision.demotions(mediump, "es300", "mediump", []) == []
    assert [x.precision for x in precision.demotions(lowp, "es300", "mediump", [])] == ["lowp"]


def test_an_f16_accumulator_planted_in_wgsl_fails_the_check(builds: dict[str, Path]) -> None:
    """WGSL's only lower precision is f16, behind `enable f16;`: planted into the blur's WGSL under a
    highp policy, both the extension and the accumulator are demotions (wgpu here has no shader-f16,
    so the draw fails too; the check says why in precision's words)."""
    rel = "wgsl/blur9.wgsl"
    st = _stages(builds["blur9"])[rel]
    text = (builds["blur9"] / rel).read_text()
    assert precision.check(rel, text, "wgsl", "highp", st["lowered_precision"], st["sha256"],
                           hashlib.sha256(text.encode()).hexdigest())["verdict"] == "pass"
    acc = re.search(r"var (phi_\d+_): vec4<f32>;", text)
    assert acc
    bad = "enable f16;\n" + text.replace(acc.group(0), f"var {acc.group(1)}: vec4<f16>;")
    c = precision.check(rel, bad, "wgsl", "highp", st["lowered_precision"], st["sha256"],
                        hashlib.sha256(bad.encode()).hexdigest())
    assert c["verdict"] == "fail" and c["edited"] is True
    assert [(d["kind"], d["name"]) for d in c["demotions"]] == [("enable", "f16"), ("declaration", acc.group(1))]
    assert str(c["reason"]).startswith(f"{rel}:1: `enable f16;`")


def test_a_qualifier_hidden_in_a_macro_or_a_half_type_is_found() -> None:
    """What a hand edit could use instead of a plain qualifier: a macro that writes one, an
    extension's float16_t (binary16 whatever it is qualified)."""
    text = ("#version 300 es\nprecision highp float;\n#define ACC mediump vec4\n#define KEEP highp\n"
            "void main() { ACC acc = vec4(0.0); highp float16_t h = float16_t(1.0); KEEP float k; }\n")
    got = [(x.line, x.kind, x.name, x.precision) for x in precision.lowered(text, "es300", "highp")]
    assert got == [(3, "define", "ACC", "mediump"), (5, "declaration", "h", "mediump")]
    assert precision.record(text, "es300", "highp") == ["mediump define ACC mediump vec4", "mediump float16_t h"]


SPRITE = """// A sprite pair, one file: VSMain + PSMain, loose globals and a matrix.
float4x4 _MVP;
float4 _Tint;
Texture2D _MainTex;
SamplerState sampler_MainTex;
struct VSIn { float3 pos : POSITION; float2 uv : TEXCOORD0; };
struct VSOut { float4 pos : SV_Position; float2 uv : TEXCOORD0; };
VSOut VSMain(VSIn v) { VSOut o; o.pos = mul(_MVP, float4(v.pos, 1.0)); o.uv = v.uv; return o; }
float4 PSMain(VSOut i) : SV_Target { return _MainTex.Sample(sampler_MainTex, i.uv) * _Tint; }
"""


def test_a_pairs_vertex_stage_is_checked_by_its_own_record(tmp_path: Path) -> None:
    """A vertex + fragment pair is one program: a demotion in its vertex stage (a varying written
    at mediump) fails it, judged by the vertex stage's own record (SPIRV-Cross's unused
    `mediump mat4 spvWorkaroundRowMajorMP` helper is in it, and forgiven)."""
    from harness.conformance import programs, run
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "sprite.hlsl").write_text(SPRITE)
    assert lutao("init", str(pkg)).returncode == 0
    build = tmp_path / "b"
    r = lutao("build", "--src", str(pkg), "--out", str(build))
    assert r.returncode == 0, r.stdout + r.stderr
    pairs = {d.target: d for d in programs.load(build, ["gl", "wgpu"]) if d.vertex_file is not None}
    assert set(pairs) == {"es100", "es300", "es300-naga", "wgsl", "wgsl-unroll"}, set(pairs)
    assert all(run.precision_check(d)["verdict"] == "pass" for d in pairs.values())
    vert = pairs["es300"].vertex_file
    assert vert is not None
    line = _edit(vert, r"\nout vec2 (\w+);", lambda m: f"\nout mediump vec2 {m.group(1)};") + 1
    c = run.precision_check(pairs["es300"])
    assert c["verdict"] == "fail" and [(d["file"], d["line"]) for d in c["demotions"]] == [(str(vert), line)]
    assert str(c["reason"]).startswith(f"{vert}:{line}: `out mediump vec2 ")
    assert all(run.precision_check(d)["verdict"] == "pass" for t, d in pairs.items() if t != "es300")
