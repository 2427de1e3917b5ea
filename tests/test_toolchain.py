"""The cross-compilation spine: reproducible, legal per target, validated, bad input handled."""

from __future__ import annotations

import hashlib
import os
import re
import shutil
from pathlib import Path

import pytest

from harness.errors import CompileError
from harness.targets import TARGETS
from harness.targets import get as get_target
from harness.toolchain import kernels_src, spirv, validate
from harness.toolchain.build import build
from harness.toolchain.reflection import load_manifest
from harness.toolchain.variants import load, output_name

from .checkout import REPO_ROOT
from .conftest import lutao

GENERATED = ("glsl_es", "wgsl")


def _tree(root: Path) -> dict[str, bytes]:
    return {f"{d}/{p.name}": p.read_bytes() for d in GENERATED for p in sorted((root / d).glob("*"))}


@pytest.fixture(scope="module")
def fresh_build(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("build")
    build(out, use_cache=False)
    return out


def test_committed_outputs_match_a_fresh_build_byte_for_byte(fresh_build: Path) -> None:
    committed, fresh = _tree(REPO_ROOT), _tree(fresh_build)
    assert sorted(committed) == sorted(fresh), "generated file set drifted: run `lutao build` and commit"
    drifted = [k for k in fresh if committed[k] != fresh[k]]
    assert not drifted, f"committed outputs drifted from hlsl_src/: {drifted}; run `lutao build` and commit"


def test_kernel_include_is_lutgens() -> None:
    assert kernels_src.KERNELS_FILE.read_text() == kernels_src.render()


def test_every_declared_variant_and_target_is_generated() -> None:
    for shader in load().values():
        for v in shader.variants.values():
            for t in v.targets:
                assert (REPO_ROOT / output_name(shader.name, v.name, t, shader.stage)).is_file()


def test_outputs_have_no_timestamps_or_absolute_paths() -> None:
    for rel, data in _tree(REPO_ROOT).items():
        text = data.decode()
        assert str(REPO_ROOT) not in text and "/tmp/" not in text, rel
        assert not re.search(r"20\d\d-\d\d-\d\d", text), rel


def test_es100_has_no_integer_mod_and_no_loops() -> None:
    for p in (REPO_ROOT / "glsl_es").glob("*.es100.*"):
        text = p.read_text()
        body = "\n".join(ln for ln in text.splitlines() if not ln.startswith("//"))
        assert "%" not in body, p.name
        assert not re.search(r"\b(while|do)\b", body), p.name
        for m in re.finditer(r"for\s*\(([^)]*)\)", body):
            assert re.fullmatch(r"\s*int \w+ = \d+; \w+ < \d+; \w+\+\+\s*", m.group(1)), (p.name, m.group(0))


def test_paper_shader_source_keeps_its_integer_mod_and_loop() -> None:
    # The source stays as the paper has it; legalisation happens in SPIR-V, not here.
    src = (REPO_ROOT / "hlsl_src" / "ssao_lut.hlsl").read_text()
    assert "iRayAlpha % 2 == 1" in src and "int iRayAlpha = texray.a * 256.0f;" in src
    assert "for (int i = 0; i < SAMPLES; i++)" in src


# --- each validator rejects a known-bad shader --------------------------------------------------

BAD_ES100 = {
    "while": "#version 100\nprecision mediump float;\nvoid main(){ float x = 0.0; while (x < 1.0) { x += 0.1; } gl_FragColor = vec4(x); }\n",
    "int_mod": "#version 100\nprecision mediump float;\nuniform int k;\nvoid main(){ int a = k % 2; gl_FragColor = vec4(float(a)); }\n",
    "noninductive_for": "#version 100\nprecision mediump float;\nuniform float n;\nvoid main(){ float s = 0.0; for (float i = 0.0; i < n; i += s) { s += 1.0; } gl_FragColor = vec4(s); }\n",
    "dynamic_index": "#version 100\nprecision mediump float;\nuniform vec4 u[4];\nuniform int k;\nvoid main(){ gl_FragColor = u[k]; }\n",
}
GOOD_ES100 = "#version 100\nprecision mediump float;\nuniform vec4 u[4];\nvoid main(){ vec4 s = vec4(0.0); for (int i = 0; i < 4; i++) { s += u[i]; } gl_FragColor = s; }\n"


@pytest.mark.parametrize("case", sorted(BAD_ES100))
def test_es100_validator_rejects_what_gles2_rejects(tmp_path: Path, case: str) -> None:
    p = tmp_path / "bad.frag"
    p.write_text(BAD_ES100[case])
    with pytest.raises(CompileError):
        validate.validate(p, get_target("es100"))


def test_es100_validator_accepts_appendix_a_loop(tmp_path: Path) -> None:
    p = tmp_path / "good.frag"
    p.write_text(GOOD_ES100)
    assert validate.validate(p, get_target("es100"))[0].ok


def test_es300_validator_rejects_bad_shader(tmp_path: Path) -> None:
    p = tmp_path / "bad.frag"
    p.write_text("#version 300 es\nprecision highp float;\nout vec4 c;\nvoid main(){ c = vec3(1.0); }\n")
    with pytest.raises(CompileError):
        validate.validate(p, get_target("es300"))


def test_naga_rejects_bad_wgsl(tmp_path: Path) -> None:
    p = tmp_path / "bad.wgsl"
    p.write_text("@fragment fn main() -> @location(0) vec4<f32> { let x: i32 = 1.5; return vec4<f32>(x); }\n")
    with pytest.raises(CompileError, match="naga"):
        validate.wgsl(p)


def test_tint_rejects_what_naga_accepts_differently(tmp_path: Path) -> None:
    if validate.tint_path() is None:
        pytest.skip("tint not on PATH: WGSL is validated by naga only on this machine")
    p = tmp_path / "bad.wgsl"
    p.write_text("fn f() { let x: i32 = 1.0; }\n")
    res = validate.subprocess.run([validate.tint_path(), str(p), "--format", "wgsl", "-o", "/dev/null"],
                                  capture_output=True, text=True)
    assert res.returncode != 0 and "error" in res.stderr + res.stdout


# --- SPIR-V passes ------------------------------------------------------------------------------

def test_lower_int_mod_replaces_every_smod() -> None:
    text = ("%int = OpTypeInt 32 1\n%float = OpTypeFloat 32\n%1 = OpExtInstImport \"GLSL.std.450\"\n"
            "%r = OpSMod %int %a %b\n%q = OpSRem %int %a %b\n")
    out = spirv.lower_int_mod(text)
    assert "OpSMod" not in out and "OpSRem" not in out
    assert "Floor" in out and "Trunc" in out


def test_quantize_pass_wraps_every_relaxed_float(tmp_path: Path) -> None:
    text = (REPO_ROOT / "wgsl" / "ssao_lut.mediump_fp16emu.wgsl").read_text()
    plain = (REPO_ROOT / "wgsl" / "ssao_lut.mediump.wgsl").read_text()
    assert text.count("pack2x16float") > 20 and "pack2x16float" not in plain


# --- manifest against what the shaders declare --------------------------------------------------

@pytest.mark.parametrize("target", list(TARGETS))
def test_manifest_names_exist_in_the_code_and_stages_link(target: str) -> None:
    folder = REPO_ROOT / TARGETS[target].folder
    man = load_manifest(folder / "manifest.json")
    mine = {k: v for k, v in man.items() if v.target == target}
    assert mine
    vert = mine[Path(output_name("fullscreen", "default", target, "vert")).name]
    for name, st in mine.items():
        text = (folder / name).read_text()
        assert st.sha256 == hashlib.sha256((folder / name).read_bytes()).hexdigest()
        for u in st.uniforms:
            field_name = u.name.split(".")[-1]
            assert re.search(rf"\b{re.escape(field_name)}\b", text), (name, u.name)
        for t in st.textures:
            assert re.search(rf"\b{re.escape(t.name)}\b", text), (name, t.name)
            assert t.state, f"{name}: texture {t.hlsl_name} has no declared sampler state"
        if st.shader == "ssao_lut":
            lut = next(t for t in st.textures if t.hlsl_name == "_SampleTex")
            assert lut.state["filter"] == "nearest" and lut.state["mips"] is False
            assert lut.state["colour_space"] == "linear"
        for itf in st.inputs + st.outputs:
            if not itf.name.startswith("gl_") and itf.name != "return":
                assert re.search(rf"\b{re.escape(itf.name)}\b", text), (name, itf.name)
        if st.stage == "frag":
            # Every varying a fragment stage reads is one the vertex stage writes, by name and
            # location (ES 1.00 links by name; WGSL by location). A floor pass may read none.
            key = (lambda i: i.location) if TARGETS[target].language == "wgsl" else (lambda i: (i.name, i.location))
            assert {key(i) for i in st.inputs} <= {key(o) for o in vert.outputs}, name
            if st.shader.startswith("ssao_"):
                assert st.inputs, name


# --- bad input: clear message, non-zero exit, nothing destroyed ---------------------------------

def test_broken_shader_names_file_and_line_and_destroys_nothing(tmp_path: Path) -> None:
    src = tmp_path / "src"
    shutil.copytree(REPO_ROOT / "hlsl_src", src)
    lines = (src / "ssao_lut.hlsl").read_text().splitlines()
    n = next(i for i, ln in enumerate(lines) if "ssao_real fSign = " in ln)
    lines[n] = "    ssao_real fSign = sign(dot(texray.xyz, undeclared_normal));"
    (src / "ssao_lut.hlsl").write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    (out / "glsl_es").mkdir(parents=True)
    keep = out / "glsl_es" / "ssao_lut.es100.frag"
    keep.write_text("previous result\n")
    res = lutao("build", "--src", str(src), "--out", str(out), "--no-cache")
    assert res.returncode != 0
    assert "Traceback" not in res.stderr
    assert "ssao_lut.hlsl" in res.stderr and f":{n + 1}:" in res.stderr and "undeclared_normal" in res.stderr
    assert keep.read_text() == "previous result\n"
    assert sorted(p.name for p in (out / "glsl_es").iterdir()) == ["ssao_lut.es100.frag"]


def test_unknown_target_and_variant_list_the_valid_ones() -> None:
    res = lutao("build", "--target", "es200")
    assert res.returncode == 2 and "valid targets: es100, es300, es300-naga, wgsl" in res.stderr
    res = lutao("build", "--variant", "nope")
    assert res.returncode == 2 and "ssao_lut.default" in res.stderr and "Traceback" not in res.stderr


def test_missing_tool_says_how_to_install_it(tmp_path: Path) -> None:
    env = os.environ | {"PATH": str(tmp_path)}
    res = lutao("build", "--no-cache", "--out", str(tmp_path), env=env)
    assert res.returncode == 3, res.stderr
    assert "glslangValidator not found" in res.stderr and "apt-get install glslang-tools" in res.stderr
    assert "Traceback" not in res.stderr


def test_doctor_lists_every_tool_with_a_version() -> None:
    res = lutao("doctor")
    assert res.returncode == 0, res.stdout + res.stderr
    for name in ("glslangValidator", "spirv-opt --split-combined-image-sampler", "spirv-cross", "naga",
                 "EGL (moderngl)", "Vulkan adapter (wgpu)"):
        assert re.search(rf"^ok\s+{re.escape(name)}\s+\S", res.stdout, re.M), name


def test_doctor_names_the_install_command_when_a_tool_is_missing(tmp_path: Path) -> None:
    res = lutao("doctor", env=os.environ | {"PATH": str(tmp_path)})
    assert res.returncode == 3
    assert re.search(r"^MISS\s+glslangValidator\s+apt-get install glslang-tools", res.stdout, re.M)


def test_spirv_passes_add_the_glsl_import_when_the_module_lacks_it() -> None:
    text = ("OpCapability Shader\nOpMemoryModel Logical GLSL450\n%int = OpTypeInt 32 1\n"
            "%float = OpTypeFloat 32\n%r = OpSMod %int %a %b\n")
    out = spirv.lower_int_mod(text)
    assert out.index('%lutao_glsl = OpExtInstImport "GLSL.std.450"') < out.index("OpMemoryModel")
    assert "OpExtInst %float %lutao_glsl Floor" in out


def test_unrolled_targets_refuse_fp16_emulation(tmp_path: Path) -> None:
    # spirv-opt -O after the rounding pass folded the sample loop to AO = 1: a refusal, not that shader.
    from harness.errors import CompileError
    from harness.toolchain import front
    from harness.toolchain.back import backend_for
    from harness.toolchain.variants import catalog
    sh = catalog()["ssao_reflect"]
    v = sh.variants["mediump_fp16emu"]
    front.compile_hlsl(sh, v, tmp_path / "base.spv")
    for t in ("es100", "wgsl-unroll"):
        with pytest.raises(CompileError, match="fp16 emulation"):
            backend_for(TARGETS[t]).prepare(tmp_path / "base.spv", tmp_path / f"{t}.spv", v, "ssao_reflect")
