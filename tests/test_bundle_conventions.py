"""Every depth convention a user's scene may have, as a test: each bundle's README code, verbatim (as
tests/test_bundle_readmes.py runs it), in the user's own scene set up with reversed Z, a far plane of
10^4 (near 0.1: far/near = 10^5), an infinite far plane, three.js's logarithmic depth buffer, and an
orthographic camera. The glue reads the convention from the engine where the engine knows it (three's
renderer.capabilities and camera.isOrthographicCamera, Babylon's engine.useReverseDepthBuffer,
camera.maxZ = 0 and camera.mode) and from the user's camera object in raw WebGL / WebGPU. The AO must
be 1 in the sky, never NaN, darker in creases and contacts than on open floor, and equal to lutao's
reference model on the glue's own G-buffer (a float one: full precision) -- orthographic cameras
included (standard and reversed Z: the world positions and the model are the orthographic ones).
What lutao cannot handle (reversed Z on WebGL 1, an orthographic camera with the paper's SSAO, a
16-bit depth texture) is refused by name, the last with the precision it costs. A planted glue bug
of each kind (the reversed flag ignored, logarithmic depth read as hyperbolic, orthographic treated
as perspective, the 16-bit refusal removed) fails it."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from . import bundle_pages as bp
from .test_bundle_readmes import REGIONS, THREE_REGIONS, _judge

pytestmark = pytest.mark.timing

SCENES = {"webgl": "webgl_scene.js", "webgpu": "webgpu_scene.js", "threejs": "three_scene.js", "babylonjs": "babylon_scene.js"}
RAW = "?w=320&h=240"
# engine, query, what the glue must have read (its `conventions`)
CASES = {
    "webgl2 reversed Z, far 1e4": ("webgl", RAW + "&reversed=1&far=1e4", {"reversedZ": True}),
    "webgl2 infinite far": ("webgl", RAW + "&infinite=1", {"reversedZ": False}),
    "webgl2 reversed Z, infinite far": ("webgl", RAW + "&reversed=1&infinite=1", {"reversedZ": True}),
    "webgl1 far 1e4": ("webgl", RAW + "&gl=1&far=1e4", {"reversedZ": False}),
    "webgpu reversed Z, far 1e4": ("webgpu", RAW + "&reversed=1&far=1e4", {"reversedZ": True}),
    "webgpu reversed Z, infinite far": ("webgpu", RAW + "&reversed=1&infinite=1", {"reversedZ": True}),
    "three.js reversedDepthBuffer, far 1e4": ("threejs", "?reversed=1&far=1e4", {"reversedZ": True}),
    "three.js logarithmicDepthBuffer, far 1e4": ("threejs", "?log=1&far=1e4", {"logarithmic": True}),
    "babylon.js useReverseDepthBuffer, maxZ 1e4": ("babylonjs", "?reversed=1&far=1e4", {"reversedZ": True}),
    "babylon.js useReverseDepthBuffer, maxZ 0 (infinite)": ("babylonjs", "?reversed=1&infinite=1", {"reversedZ": True}),
    "webgl2 orthographic": ("webgl", RAW + "&ortho=1", {"orthographic": True}),
    "webgl2 orthographic, reversed Z, far 1e4": ("webgl", RAW + "&ortho=1&reversed=1&far=1e4",
                                                 {"orthographic": True, "reversedZ": True}),
    "webgl1 orthographic": ("webgl", RAW + "&gl=1&ortho=1", {"orthographic": True}),
    "webgpu orthographic": ("webgpu", RAW + "&ortho=1", {"orthographic": True}),
    "webgpu orthographic, reversed Z, far 1e4": ("webgpu", RAW + "&ortho=1&reversed=1&far=1e4",
                                                 {"orthographic": True, "reversedZ": True}),
    "three.js OrthographicCamera": ("threejs", "?ortho=1", {"orthographic": True}),
    "three.js OrthographicCamera, reversedDepthBuffer": ("threejs", "?ortho=1&reversed=1",
                                                         {"orthographic": True, "reversedZ": True}),
    # three writes linear depth for an orthographic camera even with logarithmicDepthBuffer on.
    "three.js OrthographicCamera, logarithmicDepthBuffer": ("threejs", "?ortho=1&log=1",
                                                            {"orthographic": True, "logarithmic": False}),
    "babylon.js ORTHOGRAPHIC_CAMERA": ("babylonjs", "?ortho=1", {"orthographic": True}),
    "babylon.js ORTHOGRAPHIC_CAMERA, useReverseDepthBuffer": ("babylonjs", "?ortho=1&reversed=1",
                                                              {"orthographic": True, "reversedZ": True}),
}
REFUSED = {
    "webgl1 reversed Z": ("webgl", RAW + "&gl=1&reversed=1", "reversed Z on WebGL 1 is refused"),
    # The precision a 16-bit depth texture costs, in the sentence: near 0.1, far 20 -> 0.061 at far.
    "webgl2 DEPTH_COMPONENT16": ("webgl", RAW + "&depth16=1", "steps by 1/65536 of the depth range: 0.061 world units"),
    "webgl1 UNSIGNED_SHORT depth": ("webgl", RAW + "&gl=1&depth16=1", "steps by 1/65536 of the depth range: 0.061 world units"),
    "webgpu depth16unorm": ("webgpu", RAW + "&depth16=1", "steps by 1/65536 of the depth range: 0.061 world units"),
}


@pytest.fixture(scope="module")
def bundles(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("conventions")
    return {e: bp.export(tmp, e) for e in SCENES}


def _check(tmp_path: Path, bundle: Path, engine: str, query: str, read: dict, code: str | None = None) -> dict:
    page = bp.open_page(bp.page_folder(tmp_path, bundle, SCENES[engine], code=code), query)
    try:
        page.step()
        conv = page.js("lutaoDebug.instances[0].conventions")
        for k, v in read.items():
            assert conv[k] is v, f"the glue read {k} = {conv[k]}, the scene has {v}"
        for name in ("gbuffer", "ao", "ao_blurred"):
            img = page.image(name)
            assert np.isfinite(img).all(), f"{name}: {int((~np.isfinite(img)).sum())} values not finite"
        program = page.js("lutaoDebug.instances[0].contract.ssao")
        figures = _judge(page, program, 0.5, THREE_REGIONS if engine == "threejs" else REGIONS)
        frame = page.canvas()
        assert np.isfinite(frame).all()
        return figures
    finally:
        page.close()


@pytest.mark.parametrize("case", sorted(CASES))
def test_each_depth_convention_gives_the_models_ao_and_a_white_sky(browser_ok: None, bundles: dict[str, Path],
                                                                   tmp_path: Path, case: str) -> None:
    engine, query, read = CASES[case]
    print(case, _check(tmp_path, bundles[engine], engine, query, read))


def _refusal(tmp_path: Path, bundle: Path, engine: str, query: str) -> str:
    """What the page said: the errors a README user sees (construction, or the first frame)."""
    from playwright.sync_api import Error as PageError
    folder = bp.page_folder(tmp_path, bundle, SCENES[engine])
    try:
        page = bp.open_page(folder, query)
    except AssertionError as e:          # refused at construction: the page's own error
        return str(e)
    try:
        try:
            page.step()
        except (AssertionError, PageError) as e:
            return str(e) + " ".join(page.errors)
        return " ".join(page.errors)
    finally:
        page.close()


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_a_convention_lutao_cannot_handle_is_refused_by_name(browser_ok: None, bundles: dict[str, Path],
                                                             tmp_path: Path, case: str) -> None:
    engine, query, message = REFUSED[case]
    said = _refusal(tmp_path, bundles[engine], engine, query)
    assert message in said, said[:500]


# Each a bug a glue could have, planted in the exported bundle: the test of its case must fail.
PLANTS = {
    "webgl: the camera's reversedZ ignored": ("webgl", "webgl2 reversed Z, far 1e4", "lutao-effect.js",
                                              "reversedZ: !!(camera.reversedZ ?? defaults.reversedZ)", "reversedZ: false"),
    "webgpu: the camera's reversedZ ignored": ("webgpu", "webgpu reversed Z, far 1e4", "lutao-effect.js",
                                               "reversedZ: !!(camera.reversedZ ?? defaults.reversedZ)", "reversedZ: false"),
    "three.js: reversedDepthBuffer not read": ("threejs", "three.js reversedDepthBuffer, far 1e4", "lutao-three.js",
                                               "reversedZ: !!renderer?.capabilities?.reversedDepthBuffer", "reversedZ: false"),
    "three.js: logarithmicDepthBuffer not read": ("threejs", "three.js logarithmicDepthBuffer, far 1e4", "lutao-three.js",
                                                  "logarithmic: !!renderer?.capabilities?.logarithmicDepthBuffer",
                                                  "logarithmic: false"),
    "babylon.js: useReverseDepthBuffer not read": ("babylonjs", "babylon.js useReverseDepthBuffer, maxZ 1e4", "lutao-babylon-umd.js",
                                                   "reversedZ: !!engine.useReverseDepthBuffer", "reversedZ: false"),
    "babylon.js: maxZ 0 taken as a far plane": ("babylonjs", "babylon.js useReverseDepthBuffer, maxZ 0 (infinite)",
                                                "lutao-babylon-umd.js", "far: c.maxZ === 0 ? Infinity : c.maxZ", "far: c.maxZ || 1e4"),
}
# Orthographic treated as perspective, in each glue: the shaders' mode left at perspective (the extents
# and the linear depth right), and three's / Babylon's camera kind not read.
ORTHO_MODE = ("lutao-uniforms.js", "out._Orthographic = orthographic ? 1.0 : 0.0;", "out._Orthographic = 0.0;")
ORTHO_PLANTS = {
    "webgl: the orthographic mode not passed": ("webgl", "webgl2 orthographic", *ORTHO_MODE),
    "webgl1: the orthographic mode not passed": ("webgl", "webgl1 orthographic", *ORTHO_MODE),
    "webgpu: the orthographic mode not passed": ("webgpu", "webgpu orthographic", *ORTHO_MODE),
    "three.js: the orthographic mode not passed": ("threejs", "three.js OrthographicCamera", *ORTHO_MODE),
    "babylon.js: the orthographic mode not passed": ("babylonjs", "babylon.js ORTHOGRAPHIC_CAMERA", *ORTHO_MODE),
    "three.js: isOrthographicCamera not read": ("threejs", "three.js OrthographicCamera", "lutao-three.js",
                                                "const orthographic = !!camera?.isOrthographicCamera;",
                                                "const orthographic = false;"),
    "babylon.js: camera.mode not read": ("babylonjs", "babylon.js ORTHOGRAPHIC_CAMERA", "lutao-babylon-umd.js",
                                         "orthographic: camera.mode === C.ORTHOGRAPHIC_CAMERA", "orthographic: false"),
}


def _planted(tmp_path: Path, bundles: dict[str, Path], engine: str, f: str, old: str, new: str) -> Path:
    bundle = tmp_path / "planted"
    shutil.copytree(bundles[engine], bundle)
    text = (bundle / f).read_text()
    assert text.count(old) == 1, (old, "the plant's text is not in the glue")
    (bundle / f).write_text(text.replace(old, new))
    return bundle


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_a_planted_convention_bug_fails_the_test(browser_ok: None, bundles: dict[str, Path], tmp_path: Path,
                                                 name: str) -> None:
    from playwright.sync_api import Error as PageError
    engine, case, f, old, new = PLANTS[name]
    bundle = _planted(tmp_path, bundles, engine, f, old, new)
    _, query, _read = CASES[case]
    with pytest.raises((AssertionError, PageError)):
        _check(tmp_path, bundle, engine, query, {})


@pytest.mark.parametrize("name", sorted(ORTHO_PLANTS))
def test_orthographic_treated_as_perspective_fails_the_test(browser_ok: None, bundles: dict[str, Path], tmp_path: Path,
                                                            name: str) -> None:
    from playwright.sync_api import Error as PageError
    engine, case, *plant = ORTHO_PLANTS[name]
    bundle = _planted(tmp_path, bundles, engine, *plant)
    with pytest.raises((AssertionError, PageError)):
        _check(tmp_path, bundle, engine, CASES[case][1], {})


@pytest.mark.parametrize("engine", ["webgl", "webgpu"])
def test_the_readmes_orthographic_camera_runs_as_written(browser_ok: None, bundles: dict[str, Path], tmp_path: Path,
                                                         engine: str) -> None:
    """The raw APIs' README block for an orthographic view (its `camera`), verbatim, then the README's
    main code, in the user's orthographic scene (the same extents): the model's AO, the sky at 1.
    (three.js and Babylon.js need no code of their own: their README's code runs with the scene's
    orthographic camera in the cases above.)"""
    readme = (bundles[engine] / "README.md").read_text()
    code = bp.readme_code(readme, "orthographic") + "\n" + bp.readme_code(readme)
    print(_check(tmp_path, bundles[engine], engine, RAW + "&ortho=1", {"orthographic": True}, code=code))


# gtao samples at uv + offset from the pixel's unsnapped scrPos (hbao snaps to texel centres), and an
# orthographic radius is the same offset at every depth: measured on SwiftShader at 320x240, 28% of
# pixels then change by more than the model's ambiguity under its thousandth-of-a-pixel jitters, past
# the 15% the port verdict judges. The determined pixels are judged here instead, at the bar the
# other cases measure (hbao: 6e-6 mean against the model; gtao measured 3.6e-5 on 72% of the drawn pixels).
GTAO_ORTHO_MEAN = 1e-4


def test_gtao_takes_an_orthographic_camera_too(browser_ok: None, tmp_path: Path) -> None:
    """The other horizon program's orthographic mode (its own ViewVector and radius), reversed Z: the
    sky 1, creases and contacts darker than open floor, and the model's AO on every determined pixel."""
    import lutgen
    from harness.reference import ReferenceInputs
    from harness.stages import oracle
    from harness.toolchain.variants import catalog
    bundle = bp.export(tmp_path, "webgl", "--variant", "gtao")
    page = bp.open_page(bp.page_folder(tmp_path, bundle, SCENES["webgl"]), RAW + "&ortho=1&reversed=1")
    try:
        page.step()
        assert page.js("lutaoDebug.instances[0].conventions")["orthographic"] is True
        cam = page.js("lutaoTest.camera")
        g = bp.gbuffer_of(page.image("gbuffer"), "float")
        ao = page.image("ao")[..., 0]
        pos, mask = bp.world_positions(g, cam["eye"], cam["at"], None, cam["near"], cam["far"], bp.ortho_of(cam))
        assert (~mask).sum() > 100 and np.all(ao[~mask] == 1.0), f"AO in the sky: min {ao[~mask].min()}"
        means = bp.region_means(page.image("ao_blurred")[..., 0], pos, mask, REGIONS)
        assert means["crease"] < means["open floor"] - 0.02 and means["contact"] < means["open floor"] - 0.02, means
        h, w = ao.shape
        v = catalog()["gtao"].variants["default"]
        params = bp.scenes.camera_params(cam["near"], cam["far"], None, 0.5, w, h, 0.02, v.noise_size, bp.ortho_of(cam))
        ref = oracle.reference(v, ReferenceInputs(g, lutgen.noise_bytes(v.noise_size, 0), params, w, h), None)
        off = np.abs(ao - ref.image)[mask & ~ref.ambiguous]
        print("gtao orthographic:", means, "undetermined", float(ref.ambiguous[mask].mean()), "mean off", float(off.mean()))
        assert off.mean() < GTAO_ORTHO_MEAN, float(off.mean())
    finally:
        page.close()


def test_an_orthographic_camera_with_the_papers_ssao_is_refused_by_name(browser_ok: None, tmp_path: Path) -> None:
    """The paper's SSAO keeps its perspective radius (_SampleRange / depth): no orthographic mode, refused
    when the effect is made, naming the variant and what to export instead."""
    bundle = bp.export(tmp_path, "webgl", "--variant", "ssao_reflect")
    said = _refusal(tmp_path, bundle, "webgl", RAW + "&ortho=1")
    assert "an orthographic camera with ssao_reflect" in said and "hbao" in said, said[:500]


# Measured on SwiftShader, 320x240, hbao.d8 + blur, normals from depth, near 0.1, far 20: mean AO over
# the drawn pixels 0.9616 at 24 bits, 0.9492 at 16 (open floor 0.9999 -> 0.9953). The bar: half of it.
DEPTH16_COST = 0.006


def _drawn_mean(page: bp.Page) -> float:
    g = bp.gbuffer_of(page.image("gbuffer"), page.js("lutaoDebug.instances[0].gbufferFormat"))
    mask = ~np.all(g == np.array([0.5, 0.5, 1.0, 1.0], np.float32), axis=-1)
    return float(page.image("ao_blurred")[..., 0][mask].mean())


@pytest.mark.parametrize("gl", ["", "&gl=1"], ids=["webgl2", "webgl1"])
def test_without_the_16_bit_refusal_the_page_runs_and_loses_ao(browser_ok: None, bundles: dict[str, Path],
                                                               tmp_path: Path, gl: str) -> None:
    """The refusal removed (planted): the refusal test's sentence is gone, and what the refusal saves a
    user from is measured -- the same scene's AO at 16 bits lower than at 24 by DEPTH16_COST or more."""
    bundle = _planted(tmp_path, bundles, "webgl", "lutao-webgl.js", "if (bits !== null && bits <= 16) {", "if (false) {")
    assert "65536" not in _refusal(tmp_path, bundle, "webgl", RAW + gl + "&depth16=1")
    means = {}
    for q in ("", "&depth16=1"):
        page = bp.open_page(bp.page_folder(tmp_path, bundle, SCENES["webgl"]), RAW + gl + q)
        try:
            page.step()
            means[q or "24 bits"] = _drawn_mean(page)
        finally:
            page.close()
    print("mean AO of the drawn pixels", means)
    assert means["24 bits"] - means["&depth16=1"] >= DEPTH16_COST, means


# ---- the engines' idioms ------------------------------------------------------------------------

IDIOM_RUNS = {"webgl": ("lutao-webgl.js", RAW), "webgpu": ("lutao-webgpu.js", RAW), "threejs": ("lutao-three.js", ""),
              "babylonjs": ("lutao-babylon.js", "")}


@pytest.mark.parametrize("engine", sorted(IDIOM_RUNS))
def test_parameters_are_properties_with_an_output_enum(browser_ok: None, bundles: dict[str, Path], tmp_path: Path,
                                                       engine: str) -> None:
    """`ao.radius = 0.8` changes the AO as setParameters does (judged against the model at 0.8), an
    OUTPUT enum names the modes, a value out of range throws, and (sealed objects) a mistyped
    property write throws instead of changing nothing."""
    module, query = IDIOM_RUNS[engine]
    page = bp.open_page(bp.page_folder(tmp_path, bundles[engine], SCENES[engine]), query)
    try:
        page.step()
        said = page.js(f"""async () => {{
            const a = lutaoDebug.instances[0];
            const m = await import('./lutao/{module}');
            const out = {{ enum: m.OUTPUT.AO, static: a.constructor.OUTPUT?.SPLIT ?? null }};
            a.radius = 0.8;
            out.radius = a.parameters.radius;
            try {{ a.radius = -1; out.range = 'no error'; }} catch (e) {{ out.range = e.message; }}
            try {{ a.raduis = 3; out.typo = 'no error'; }} catch (e) {{ out.typo = e.message; }}
            return out;
        }}""")
        assert said["enum"] == "ao", said
        if engine in ("threejs", "babylonjs"):
            assert said["static"] == "split", said
        assert said["radius"] == 0.8, said
        assert "radius" in said["range"], said
        assert said["typo"] != "no error" and "raduis" in said["typo"], said
        page.step()
        program = page.js("lutaoDebug.instances[0].contract.ssao")
        _judge(page, program, 0.8, THREE_REGIONS if engine == "threejs" else REGIONS)
    finally:
        page.close()
