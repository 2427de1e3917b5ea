"""Every depth convention a user's scene may have, as a test: each bundle's README code, verbatim (as
tests/test_bundle_readmes.py runs it), in the user's own scene set up with reversed Z, a far plane of
10^4 (near 0.1: far/near = 10^5), an infinite far plane, three.js's logarithmic depth buffer, and an
orthographic camera. The glue reads the convention from the engine where the engine knows it (three's
renderer.capabilities and camera.isOrthographicCamera, Babylon's engine.useReverseDepthBuffer,
camera.maxZ = 0 and camera.mode) and from the user's camera object in raw WebGL / WebGPU. The AO must
be 1 in the sky, never NaN, darker in creases and contacts than on open floor, and equal to lutao's
reference model on the glue's own G-buffer (a float one: full precision); what lutao cannot handle
(an orthographic camera, reversed Z on WebGL 1) is refused by name. A planted glue bug of each kind
(the reversed flag ignored, logarithmic depth read as hyperbolic, orthographic treated as
perspective) fails it."""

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
}
REFUSED = {
    "webgl2 orthographic": ("webgl", RAW + "&ortho=1", "orthographic cameras are not supported"),
    "webgpu orthographic": ("webgpu", RAW + "&ortho=1", "orthographic cameras are not supported"),
    "three.js OrthographicCamera": ("threejs", "?ortho=1", "orthographic cameras are not supported"),
    "babylon.js ORTHOGRAPHIC_CAMERA": ("babylonjs", "?ortho=1", "orthographic cameras are not supported"),
    "webgl1 reversed Z": ("webgl", RAW + "&gl=1&reversed=1", "reversed Z on WebGL 1 is refused"),
}


@pytest.fixture(scope="module")
def bundles(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("conventions")
    return {e: bp.export(tmp, e) for e in SCENES}


def _check(tmp_path: Path, bundle: Path, engine: str, query: str, read: dict) -> dict:
    page = bp.open_page(bp.page_folder(tmp_path, bundle, SCENES[engine]), query)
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
ORTHO_PLANTS = {
    f"{e}: orthographic treated as perspective": (e, case) for case, (e, _, msg) in REFUSED.items() if "orthographic" in msg
}


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_a_planted_convention_bug_fails_the_test(browser_ok: None, bundles: dict[str, Path], tmp_path: Path,
                                                 name: str) -> None:
    from playwright.sync_api import Error as PageError
    engine, case, f, old, new = PLANTS[name]
    bundle = tmp_path / "planted"
    shutil.copytree(bundles[engine], bundle)
    text = (bundle / f).read_text()
    assert text.count(old) == 1, (name, "the plant's text is not in the glue")
    (bundle / f).write_text(text.replace(old, new))
    _, query, _read = CASES[case]
    with pytest.raises((AssertionError, PageError)):
        _check(tmp_path, bundle, engine, query, {})


@pytest.mark.parametrize("name", sorted(ORTHO_PLANTS))
def test_orthographic_treated_as_perspective_fails_the_test(browser_ok: None, bundles: dict[str, Path], tmp_path: Path,
                                                            name: str) -> None:
    engine, case = ORTHO_PLANTS[name]
    bundle = tmp_path / "planted"
    shutil.copytree(bundles[engine], bundle)
    f = bundle / "lutao-effect.js"
    old = "  if (c.orthographic) {\n"
    assert f.read_text().count(old) == 1
    f.write_text(f.read_text().replace(old, "  if (false) {\n"))
    _, query, message = REFUSED[case]
    assert message not in _refusal(tmp_path, bundle, engine, query)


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
