"""`lutao export`: each bundle as a user gets it. The web bundles are loaded by a page in headless
Chromium with their own loader, LUT and uniform formulas on a lutao scene and judged against the
reference model by the port thresholds; a planted bundle bug fails. The Unity bundle's shader
programs compile with glslang's HLSL front end under a UnityCG-shaped prelude (Unity is not here)."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from harness import scenes
from harness.stages import compare, inputs, oracle, verdict
from harness.toolchain.variants import catalog

from .checkout import REPO_ROOT
from .conftest import HANG_CAP, lutao

PRELUDE = Path(__file__).with_name("unity_prelude")
ENGINES = ["webgl", "webgpu", "threejs", "babylonjs", "unity"]


@pytest.fixture(scope="module")
def bundles(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("bundles")
    for e in ENGINES:
        res = lutao("export", "--engine", e, "--out", str(root / e))
        assert res.returncode == 0, res.stderr
    return root


def test_every_bundle_is_self_contained_with_a_short_readme(bundles: Path) -> None:
    for e in ENGINES:
        readme = (bundles / e / "README.md").read_text()
        # One screen and a half: the main code, the fallback path the engine may need, the variants.
        assert len(readme.splitlines()) <= 80, e
        if e != "unity":
            c = json.loads((bundles / e / "contract.json").read_text())
            for p in c["programs"].values():
                for st in p["stages"].values():
                    assert (bundles / e / st["file"]).is_file(), (e, st["file"])
            if c["lut"] is not None:
                assert (bundles / e / "lut.bin").stat().st_size == c["lut"]["width"] * c["lut"]["height"] * 4
            n = c["noise"]
            assert (bundles / e / "noise.bin").stat().st_size == n["width"] * n["height"] * 3
            for ref in re.findall(r"from '\./([\w.-]+\.js)'", "".join(
                    f.read_text() for f in (bundles / e).glob("*.js"))):
                assert (bundles / e / ref).is_file(), (e, ref)


@pytest.mark.parametrize("args, message", [
    (["--engine", "godot"], "unknown engine 'godot'"),
    (["--engine", "webgl", "--variant", "ssao_nope"], "unknown variant 'ssao_nope'"),
    (["--engine", "webgl", "--variant", "ssao_lut.signed", "--lut-encoding", "paper"], "decodes signed"),
])
def test_bad_export_requests_are_one_message(tmp_path: Path, args: list[str], message: str) -> None:
    res = lutao("export", *args, "--out", str(tmp_path / "b"))
    assert res.returncode == 2 and message in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize("engine", ["unity", "webgl"])
def test_exporting_again_replaces_the_bundle(tmp_path: Path, engine: str) -> None:
    for variant in ("ssao_lut", "ssao_reflect"):
        res = lutao("export", "--engine", engine, "--variant", variant, "--out", str(tmp_path / "b"))
        assert res.returncode == 0, res.stderr
    assert "ssao_reflect" in (tmp_path / "b" / ".lutao-bundle").read_text()


def test_export_does_not_overwrite_a_folder_that_is_not_a_bundle(tmp_path: Path) -> None:
    (tmp_path / "mine.txt").write_text("keep me")
    res = lutao("export", "--engine", "webgl", "--out", str(tmp_path))
    assert res.returncode == 2 and "not empty" in res.stderr
    assert (tmp_path / "mine.txt").read_text() == "keep me"


# ---- Unity: the shader programs under a UnityCG-shaped prelude --------------------------------------

def _unity_programs(shaders: Path) -> list[tuple[str, str, str, str]]:
    out = []
    for sh in sorted(shaders.glob("*.shader")):
        text = sh.read_text()
        body = text[text.index("CGPROGRAM") + len("CGPROGRAM"):text.index("ENDCG")]
        entries = dict(re.findall(r"#pragma (vertex|fragment) (\w+)", body))
        prog = "\n".join(ln for ln in body.splitlines() if not ln.strip().startswith("#pragma"))
        out += [(sh.name, prog, "vert", entries["vertex"]), (sh.name, prog, "frag", entries["fragment"])]
    return out


def _glslang(prog: str, stage: str, entry: str, include: Path, tmp: Path) -> subprocess.CompletedProcess:
    src = tmp / f"prog_{stage}.hlsl"
    src.write_text(prog)
    return subprocess.run(["glslangValidator", "-D", "-V", "-S", stage, "-e", entry, f"-I{PRELUDE}",
                           f"-I{include}", str(src), "-o", str(tmp / "out.spv")], capture_output=True, text=True)


def test_unity_shader_programs_compile_after_unitycg(bundles: Path, tmp_path: Path) -> None:
    shaders = bundles / "unity" / "Shaders"
    progs = _unity_programs(shaders)
    assert {p[0] for p in progs} == {"LutaoSSAO.shader", "LutaoBlur.shader", "LutaoComposite.shader"}
    for name, prog, stage, entry in progs:
        res = _glslang(prog, stage, entry, shaders, tmp_path)
        assert res.returncode == 0, f"{name} {stage}: {res.stdout[-600:]}"


def test_unity_codec_that_does_not_step_aside_is_caught(bundles: Path, tmp_path: Path) -> None:
    planted = tmp_path / "Shaders"
    shutil.copytree(bundles / "unity" / "Shaders", planted)
    p = planted / "depthnormals.hlsli"
    p.write_text(p.read_text().replace("#ifndef UNITY_CG_INCLUDED", "#if 1"))
    _, prog, stage, entry = next(x for x in _unity_programs(planted) if x[0] == "LutaoSSAO.shader" and x[2] == "frag")
    res = _glslang(prog, stage, entry, planted, tmp_path)
    assert res.returncode != 0 and "already has a body" in res.stdout


def test_unity_lut_import_settings_keep_the_sign_code(tmp_path: Path) -> None:
    assert lutao("export", "--engine", "unity", "--variant", "ssao_lut", "--out", str(tmp_path / "u")).returncode == 0
    meta = (tmp_path / "u" / "Textures" / "lut.png.meta").read_text()
    for key, want in (("sRGBTexture", "0"), ("enableMipMap", "0"), ("filterMode", "0"), ("textureCompression", "0"),
                      ("alphaIsTransparency", "0"), ("alphaUsage", "1"), ("nPOTScale", "0")):
        assert re.search(rf"^\s*{key}: {want}$", meta, re.M), key


# ---- the web bundles in headless Chromium, judged against the reference model -------------------------

SCENE, RES = "crease", (96, 96)


def _render_bundle(folder: Path, engine: str, program: str, target: str) -> np.ndarray:
    from harness.runners import browser
    s = scenes.load(SCENE)
    gb = scenes.gbuffer(s, *RES)
    base = browser.session().mount(folder)
    cam = {"near": s.camera.near, "far": s.camera.far, "fovY": s.camera.fov_y, "radius": s.radius,
           "width": RES[0], "height": RES[1]}
    out = browser.session().call("lutaoBundleRender", {
        "engine": engine, "base": base, "program": program, "target": target, "camera": cam,
        "gbuffer": {"width": RES[0], "height": RES[1], "data": base64.b64encode(gb.encoded.tobytes()).decode()}})
    return np.frombuffer(base64.b64decode(str(out)), dtype=np.float32).reshape(RES[1], RES[0], 4)[..., 0]


def _port_status(img: np.ndarray, program: str, runtime: str, target: str) -> tuple[str, str]:
    """The matrix's own port judgement of one image: the reference model for the same scene, LUT and
    uniforms (computed by lutao, not by the bundle), under the rule's thresholds."""
    from harness.runners import browser
    shader, _, variant = program.partition(".")
    v = catalog()[shader].variants[variant or "default"]
    si = inputs.scene_inputs(SCENE, *RES, v.noise_size)
    renderer = browser.renderer_string(runtime)
    lut = inputs.lut_for(inputs.LutSpec(v.lut_encodings[0], "rgba8"), v.samples, renderer, runtime,
                         v.noise_size) if v.lut_encodings else None
    ref = oracle.reference(v, si.reference(), lut.returned if lut else None)
    th = verdict.thresholds()["vs_reference"]
    m = compare.vs_reference(img, ref.lo, ref.hi, ref.ambiguous, th[ref.rule] | {"warn": th["warn"]}, ref.gap_mean)
    return verdict.port_status(m, img, ref.rule, [], None, renderer, target, shader)


WEB = [("webgl", "es100", "webgl1"), ("webgl", "es300", "webgl2"), ("webgpu", "wgsl", "webgpu"),
       ("threejs", "es300", "threejs"), ("babylonjs", "es100", "webgl2"), ("babylonjs", "wgsl", "webgpu")]


@pytest.mark.parametrize("engine, target, runtime", WEB)
@pytest.mark.parametrize("program", ["ssao_lut", "ssao_reflect"])
def test_web_bundle_matches_the_reference_model(browser_ok: None, tmp_path: Path, engine: str, target: str,
                                                runtime: str, program: str) -> None:
    folder = tmp_path / engine
    res = lutao("export", "--engine", engine, "--variant", program, "--out", str(folder))
    assert res.returncode == 0, res.stderr
    img = _render_bundle(folder, engine, program, target)
    status, why = _port_status(img, program, runtime, target)
    assert status == "pass", why


@pytest.mark.parametrize("engine, target, runtime", WEB)
def test_a_bundle_with_a_flipped_lut_fails(browser_ok: None, tmp_path: Path, engine: str, target: str,
                                           runtime: str) -> None:
    # The commonest real bundle bug: the LUT uploaded top row first (an <img> without the flip).
    folder = tmp_path / engine
    assert lutao("export", "--engine", engine, "--variant", "ssao_lut", "--out", str(folder)).returncode == 0
    c = json.loads((folder / "contract.json").read_text())
    lut = np.frombuffer((folder / "lut.bin").read_bytes(), np.uint8).reshape(c["lut"]["height"], c["lut"]["width"], 4)
    (folder / "lut.bin").write_bytes(np.ascontiguousarray(lut[::-1]).tobytes())
    status, _ = _port_status(_render_bundle(folder, engine, "ssao_lut", target), "ssao_lut", runtime, target)
    assert status == "fail"


def test_bundle_uniform_formulas_are_lutaos(browser_ok: None) -> None:
    from harness.runners import browser
    s = scenes.load(SCENE)
    browser.session().mount(REPO_ROOT / "harness" / "export" / "web")
    got = browser.session().page.evaluate(
        """async (c) => (await import('/bundle/lutao-uniforms.js')).uniformsFromCamera(c, {noise_size: 16})""",
        {"near": s.camera.near, "far": s.camera.far, "fovY": s.camera.fov_y, "radius": s.radius, "width": 160,
         "height": 90})
    want = scenes.shader_params(s, 160, 90)
    for k, v in want.items():
        assert np.allclose(got[k], v, rtol=1e-6), k


# ---- the demos: the G-buffer adapter on three.js's and WebGPU's own depth buffers --------------------

def _performance_hint(text: str) -> bool:
    """Chromium's WebGL performance notes (from 156.0.8078.149: "GPU stall due to ReadPixels", for the
    readback the test itself asks for) are advice, not an error of the demo."""
    return "GL Driver Message (OpenGL, Performance" in text


def _demo(folder: Path) -> tuple[dict, np.ndarray]:
    from harness.runners import browser
    s = browser.session()
    s.mount(folder)
    page = s.browser.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if m.type in ("error", "warning")
            and not _performance_hint(m.text) else None)
    page.add_init_script("for (const e of ['error', 'unhandledrejection']) "
                         "window.addEventListener(e, () => { window.lutaoDemoFailed = true; });")
    try:
        page.goto(f"http://127.0.0.1:{s.server.server_address[1]}/bundle/demo.html")
        # The demo posts its result (an event); a page error ends the wait at once instead of a timeout.
        page.wait_for_function("window.lutaoDemo !== undefined || window.lutaoDemoFailed === true",
                               timeout=HANG_CAP * 1000)
        assert not errors, errors[:3]
        stats = page.evaluate("window.lutaoDemo")
        ao = np.array(page.evaluate("Array.from(window.lutaoDemoAO)"), dtype=np.float64) / 255.0
    finally:
        page.close()
    assert not errors, errors[:3]
    return stats, ao.reshape(stats["height"], stats["width"])


def _export_demo(tmp: Path, engine: str, plant: str = "") -> Path:
    folder = tmp / engine
    assert lutao("export", "--engine", engine, "--variant", "ssao_lut.tiled", "--out", str(folder)).returncode == 0
    if plant:
        demo = folder / "demo.html"
        old, new = plant.split(" -> ")
        assert old in demo.read_text()
        demo.write_text(demo.read_text().replace(old, new))
    return folder


# Measured (SwiftShader, 640x360, corrected LUT): the two demos' blurred AO differ by 0.0002 mean
# (at most 3 steps of 255); with WebGPU's own row order by 0.096.
DEMO_AGREEMENT = 0.002


@pytest.mark.timing
def test_three_and_webgpu_demos_give_the_same_ao(browser_ok: None, tmp_path: Path) -> None:
    s3, a3 = _demo(_export_demo(tmp_path, "threejs"))
    sg, ag = _demo(_export_demo(tmp_path, "webgpu"))
    for s in (s3, sg):
        assert s["min"] < 0.6 and s["max"] == 1.0, s     # occluded corners and open floor
    assert float(np.abs(a3 - ag).mean()) <= DEMO_AGREEMENT


@pytest.mark.timing
def test_webgpu_demo_with_webgpus_own_row_order_is_caught(browser_ok: None, tmp_path: Path) -> None:
    # WebGPU's framebuffer is top row first; lutao's passes read row 0 as the bottom.
    _, a3 = _demo(_export_demo(tmp_path, "threejs"))
    _, ag = _demo(_export_demo(tmp_path, "webgpu", plant="0, -f, 0, 0 -> 0, f, 0, 0"))
    assert float(np.abs(a3 - ag).mean()) > DEMO_AGREEMENT


def test_a_missing_browser_makes_its_cells_unsupported_with_the_reason(tmp_path: Path) -> None:
    import os
    m = tmp_path / "matrix.toml"
    m.write_text('[defaults]\nscene = ["crease"]\nresolution = [[96, 96]]\nlut_format = ["rgba8"]\n'
                 'lut_filter = ["nearest"]\npremultiplied = [false]\n\n[[group]]\nquick = true\n'
                 'shader = ["ssao_reflect"]\nvariant = ["default"]\ntarget = ["es300"]\nbrowser = ["webgl2"]\n')
    env = os.environ | {"LUTAO_CHROMIUM": str(tmp_path / "no-chromium")}
    res = lutao("matrix", "--quick", "--matrix", str(m), "--out", str(tmp_path / "out"), env=env)
    assert res.returncode == 0, res.stderr
    [rec] = [json.loads(ln) for ln in (tmp_path / "out" / "results.jsonl").read_text().splitlines()]
    assert rec["status"] == "unsupported" and "Chromium" in rec["explanation"]


def test_the_contract_says_what_each_program_outputs_and_the_noise_its_size(tmp_path: Path) -> None:
    assert lutao("export", "--engine", "webgl", "--variant", "ssao_lut.noise32", "--out", str(tmp_path / "b")).returncode == 0
    c = json.loads((tmp_path / "b" / "contract.json").read_text())
    assert c["noise"]["width"] == c["noise"]["height"] == 32
    assert (tmp_path / "b" / "noise.bin").stat().st_size == 32 * 32 * 3
    enc = c["programs"]["gbuffer_encode.default.es300"]["output"]
    assert "DepthNormals" in enc["meaning"] and "ambient" not in enc["meaning"]
    assert "ambient" in c["programs"]["ssao_lut.noise32.es300"]["output"]["meaning"]
