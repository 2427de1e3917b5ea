"""A new user's first hour, as a test: each bundle's README code, verbatim, in a scene of the user's
own (not lutao's), in headless Chromium (SwiftShader), for two frames and after a resize. The AO
must be 1 in the sky, darker in creases and contacts than on open floor, free of the paper's tile
blocks, the same in frame 1 and frame 2, composited as the README says, and equal to lutao's
reference model of the same program on the same G-buffer by the port thresholds. A planted bug in
each glue fails it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from . import bundle_pages as bp
from .conftest import HANG_CAP

pytestmark = pytest.mark.timing

# The user's scene (tests/web/webgl_scene.js): ground y = 0, wall z = -1.5, a box at x -1.35..-0.45
# against the wall, a sphere of radius 0.5 at (0.7, 0.5, 0.2) on the ground.
ON_GROUND = 0.03
REGIONS = {
    "crease": lambda x, y, z: (y < ON_GROUND) & (z > -1.5) & (z < -1.3) & (x > 1.0) & (x < 3.5),
    "contact": lambda x, y, z: (y < ON_GROUND) & (np.hypot(x - 0.7, z - 0.2) > 0.05) & (np.hypot(x - 0.7, z - 0.2) < 0.35),
    "open floor": lambda x, y, z: (y < ON_GROUND) & (z > 0.9) & (z < 3.0) & (np.hypot(x - 0.7, z - 0.2) > 1.3),
}
# Measured on SwiftShader, 320x240, hbao and the blur: ... (see the test's output); the blocks of the
# paper's stretched tile give ...
BLOCKINESS_MAX = 1.6
DARKER_BY = 0.02


# The three.js user's scene (tests/web/three_scene.js): ground y = 0, walls z = -1.5 and x = -2.5, a
# box at x -1.35..-0.45 against the wall, a small box at x 1.25..1.75, z 0.75..1.25, a torus knot
# floating at (0.3, 0.75, 0.5).
def _from_box2(x, z):
    return np.hypot(np.maximum(0, np.maximum(1.25 - x, x - 1.75)), np.maximum(0, np.maximum(0.75 - z, z - 1.25)))


THREE_REGIONS = {
    "crease": lambda x, y, z: (y < ON_GROUND) & (z > -1.5) & (z < -1.3) & (x > 0.9) & (x < 2.5),
    "contact": lambda x, y, z: (y < ON_GROUND) & (_from_box2(x, z) > 0.02) & (_from_box2(x, z) < 0.25),
    "open floor": lambda x, y, z: (y < ON_GROUND) & (z > 1.6) & (z < 3.0) & (x > -1.5) & (x < 0.6)
    & (np.hypot(x - 0.3, z - 0.5) > 1.2),
}


def _judge(page: bp.Page, program: str, radius: float, regions: dict = REGIONS) -> dict:
    """Everything the user must see in the current frame; returns the figures for the report."""
    cam = page.js("lutaoTest.camera")
    g = bp.gbuffer_of(page.image("gbuffer"), page.js("lutaoDebug.instances[0].gbufferFormat"))
    ao = page.image("ao")[..., 0]
    blurred = page.image("ao_blurred")[..., 0]
    pos, mask = bp.world_positions(g, cam["eye"], cam["at"], cam.get("fovY"), cam["near"], cam["far"], bp.ortho_of(cam))
    assert (~mask).sum() > 100, "the scene shows no sky"
    assert np.all(ao[~mask] == 1.0), f"AO in the sky: min {ao[~mask].min()}"
    means = bp.region_means(blurred, pos, mask, regions)
    assert means["crease"] < means["open floor"] - DARKER_BY, means
    assert means["contact"] < means["open floor"] - DARKER_BY, means
    blocks = bp.blockiness(blurred, mask)
    assert blocks < BLOCKINESS_MAX, f"tile blocks: {blocks:.2f}"
    status, why, m = bp.model_check(g, ao, program, cam, radius)
    assert status == "pass", why
    return {"regions": means, "blockiness": blocks, "vs_model_mean": m["mean"], "size": ao.shape}


def _composited(page: bp.Page) -> None:
    """The canvas is the scene's colour times the blurred AO (the default output)."""
    c = page.js("lutaoTest.color()")
    colour = np.asarray(c["data"], np.float64).reshape(c["height"], c["width"], 4)
    ao = page.image("ao_blurred")[..., :1].astype(np.float64)
    want = colour[..., :3] * ao
    got = page.canvas()[..., :3].astype(np.float64)
    assert np.abs(got - want).max() <= 1.0, np.abs(got - want).max()


def _run(tmp_path: Path, bundle: Path, query: str = "", scene: str = "webgl_scene.js", regions: dict = REGIONS,
         engine_resize: bool = False, block: str = "") -> dict:
    """Two frames, a resize, a parameter changed alone: the README's code, judged at each step.
    `engine_resize`: the window resizes (the engine's own handler in the README does the rest);
    else the page's canvas and targets are resized as a raw-API page would. `block`: the README's
    alternative path (```js <block>) instead of its main code."""
    page = bp.open_page(bp.page_folder(tmp_path, bundle, scene, block=block), query)
    program = page.js("lutaoDebug.instances[0].contract.ssao")
    try:
        page.step()
        frame1 = page.canvas()
        first = _judge(page, program, 0.5, regions)
        if not engine_resize:
            _composited(page)
        page.step()
        assert np.array_equal(page.canvas(), frame1), "frame 2 differs from frame 1"
        assert page.js("lutaoTest.error()") == 0
        if engine_resize:
            page.page.set_viewport_size({"width": 256, "height": 200})
        else:
            page.js("lutaoTest.resize(256, 200)")
        # The window's resize event reaches the README's handler in a task of its own: wait for it.
        page.page.wait_for_function("lutaoDebug.instances[0].size.width === 256", timeout=HANG_CAP * 1000, polling=50)
        page.step()
        second = _judge(page, program, 0.5, regions)
        assert second["size"] == (200, 256)
        # A parameter changed alone: the camera and the rest stay as they were.
        page.js("lutaoDebug.instances[0].setParameters({ radius: 0.8 })")
        page.step()
        third = _judge(page, program, 0.8, regions)
        return {"first": first, "resized": second, "radius 0.8": third}
    finally:
        page.close()


@pytest.fixture(scope="module")
def webgl_bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return bp.export(tmp_path_factory.mktemp("webgl"), "webgl")


@pytest.mark.parametrize("query", ["?w=320&h=240", "?w=320&h=240&gl=1"], ids=["webgl2", "webgl1"])
def test_the_webgl_readme_works_as_written(browser_ok: None, webgl_bundle: Path, tmp_path: Path, query: str) -> None:
    figures = _run(tmp_path, webgl_bundle, query)
    print(figures)


# Each a bug a glue could have, planted in the exported bundle: the test above must fail on it.
WEBGL_PLANTS = {
    "the engine's VAO left unrestored": ("lutao-webgl.js", "  if (gl2) gl.bindVertexArray(s.vao);\n", "\n"),
    "the radius ignored": ("lutao-effect.js", "radius: params.radius,", "radius: 0.5,"),
    "attribute 0 of the bound VAO rewritten": ("lutao-webgl.js", "  if (vao) bindVao(vao);\n  gl.bindBuffer(gl.ARRAY_BUFFER, vbo);",
                                               "  gl.bindBuffer(gl.ARRAY_BUFFER, vbo);"),
}


def test_the_papers_lut_shows_its_tile_blocks_and_the_test_sees_them(browser_ok: None, tmp_path: Path) -> None:
    """The block check can fail: the paper's addressing (one tile over the screen) is refused."""
    bundle = bp.export(tmp_path, "webgl", "--variant", "ssao_lut")
    with pytest.raises(AssertionError, match="tile blocks"):
        _run(tmp_path, bundle, "?w=320&h=240")


def test_the_webgl_demo_runs(browser_ok: None, webgl_bundle: Path, tmp_path: Path) -> None:
    from harness.runners import browser
    s = browser.session()
    s.mount(webgl_bundle)
    for query in ("", "?gl=1"):
        p = s.browser.new_page()
        errors: list[str] = []
        p.on("pageerror", lambda e, errors=errors: errors.append(str(e)))
        try:
            p.goto(f"http://127.0.0.1:{s.server.server_address[1]}/bundle/demo.html{query}")
            p.wait_for_function("window.lutaoDemo !== undefined || window.lutaoDemoFailed", timeout=HANG_CAP * 1000)
            stats = p.evaluate("window.lutaoDemo")
        finally:
            p.close()
        assert not errors, errors
        assert stats["max"] == 1.0 and stats["min"] < 0.8, stats


@pytest.fixture(scope="module")
def webgpu_bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return bp.export(tmp_path_factory.mktemp("webgpu"), "webgpu")


def test_the_webgpu_readme_works_as_written(browser_ok: None, webgpu_bundle: Path, tmp_path: Path) -> None:
    figures = _run(tmp_path, webgpu_bundle, "?w=320&h=240", "webgpu_scene.js")
    print(figures)


WEBGPU_PLANTS = {
    "WebGPU's row order not turned": ("lutao-webgpu.js", "{ flipped: true });", "{ flipped: false });"),
    "the radius ignored": ("lutao-effect.js", "radius: params.radius,", "radius: 0.5,"),
}


@pytest.fixture(scope="module")
def three_bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return bp.export(tmp_path_factory.mktemp("three"), "threejs")


def test_the_threejs_readme_works_as_written(browser_ok: None, three_bundle: Path, tmp_path: Path) -> None:
    figures = _run(tmp_path, three_bundle, scene="three_scene.js", regions=THREE_REGIONS, engine_resize=True)
    print(figures)


THREE_PLANTS = {
    "the radius ignored": ("lutao-effect.js", "radius: params.radius,", "radius: 0.5,"),
    "the resize's height ignored": ("lutao-three.js", "    this.width = width;\n    this.height = height;\n  }\n\n  targetFor",
                                    "    this.width = width;\n  }\n\n  targetFor"),
}


# The README's fallback path (```js own-render: the pass renders normals and depth itself).
THREE_OWN_PLANTS = {
    "the scene's override material left set": ("lutao-three.js", "    this.scene.overrideMaterial = saved.override;\n", ""),
}


@pytest.fixture(scope="module")
def babylon_bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return bp.export(tmp_path_factory.mktemp("babylon"), "babylonjs")


def test_the_babylonjs_readme_works_as_written(browser_ok: None, babylon_bundle: Path, tmp_path: Path) -> None:
    figures = _run(tmp_path, babylon_bundle, scene="babylon_scene.js", engine_resize=True)
    print(figures)


# (The prepass depth left bilinear is no longer a plant: every pass now reads the depth at texel
# centres -- the calibrated hbao too -- where bilinear and nearest return the same texel.)
BABYLON_PLANTS = {
    "the fov's radians read as degrees": ("lutao-babylon-umd.js", "fovYRadians: c.fov", "fovY: c.fov"),
}

# The README's fallback path (```js own-render: the scene's depth renderer).
BABYLON_OWN_PLANTS = {
    "Babylon's linear depth taken for window depth": ("lutao-babylon-umd.js", "scene.enableDepthRenderer(camera, true, true,",
                                                      "scene.enableDepthRenderer(camera, false, true,"),
}


def test_output_modes_and_half_resolution_in_a_users_page(browser_ok: None, webgl_bundle: Path, tmp_path: Path) -> None:
    """The parameters a user changes at run time: AO alone on the canvas, the split view, half
    resolution (upsampled depth-aware), the blur off; each still AO a user can use."""
    page = bp.open_page(bp.page_folder(tmp_path, webgl_bundle, "webgl_scene.js"), "?w=320&h=240")
    try:
        page.step()
        page.js("lutaoDebug.instances[0].setParameters({ output: 'ao' })")
        page.step()
        ao = page.image("ao_blurred")[..., 0]
        canvas = page.canvas()
        assert np.abs(canvas[..., 0].astype(float) - np.round(ao * 255)).max() <= 1
        assert np.array_equal(canvas[..., 0], canvas[..., 1]) and np.array_equal(canvas[..., 0], canvas[..., 2])
        page.js("lutaoDebug.instances[0].setParameters({ output: 'split', split: 0.5 })")
        page.step()
        c = page.js("lutaoTest.color()")
        colour = np.asarray(c["data"], np.uint8).reshape(c["height"], c["width"], 4)
        split = page.canvas()
        assert np.array_equal(split[:, :160, :3], colour[:, :160, :3])          # left: the scene alone
        assert not np.array_equal(split[:, 160:, :3], colour[:, 160:, :3])      # right: composited
        page.js("lutaoDebug.instances[0].setParameters({ output: 'ao', scale: 0.5 })")
        page.step()
        assert page.image("ao").shape[:2] == (120, 160) and page.image("ao_full").shape[:2] == (240, 320)
        cam = page.js("lutaoTest.camera")
        g = bp.gbuffer_of(page.image("gbuffer"), page.js("lutaoDebug.instances[0].gbufferFormat"))
        pos, mask = bp.world_positions(g, cam["eye"], cam["at"], cam.get("fovY"), cam["near"], cam["far"], bp.ortho_of(cam))
        half = bp.region_means(page.image("ao_blurred")[..., 0], pos, mask, REGIONS)
        assert half["crease"] < half["open floor"] - DARKER_BY and half["contact"] < half["open floor"] - DARKER_BY, half
        page.js("lutaoDebug.instances[0].setParameters({ scale: 1, blur: false })")
        page.step()
        raw = page.image("ao")[..., 0]
        canvas = page.canvas()
        assert np.abs(canvas[..., 0].astype(float) - np.round(raw * 255)).max() <= 1      # the raw AO, unblurred
        with pytest.raises(Exception, match="radius"):
            page.js("lutaoDebug.instances[0].setParameters({ radius: -1 })")
        with pytest.raises(Exception, match="unknown parameter"):
            page.js("lutaoDebug.instances[0].setParameters({ radious: 1 })")
    finally:
        page.close()


# How each engine's README test is run, for the planted bugs below.
RUNS = {"webgl": {"query": "?w=320&h=240"}, "webgpu": {"query": "?w=320&h=240", "scene": "webgpu_scene.js"},
        "threejs": {"scene": "three_scene.js", "regions": THREE_REGIONS, "engine_resize": True},
        "threejs-own": {"scene": "three_scene.js", "regions": THREE_REGIONS, "engine_resize": True, "block": "own-render"},
        "babylonjs": {"scene": "babylon_scene.js", "engine_resize": True},
        "babylonjs-own": {"scene": "babylon_scene.js", "engine_resize": True, "block": "own-render"}}
PLANTS = [(engine, name, plant) for engine, plants in (("webgl", WEBGL_PLANTS), ("webgpu", WEBGPU_PLANTS),
                                                       ("threejs", THREE_PLANTS), ("threejs-own", THREE_OWN_PLANTS),
                                                       ("babylonjs", BABYLON_PLANTS), ("babylonjs-own", BABYLON_OWN_PLANTS))
          for name, plant in sorted(plants.items())]


@pytest.mark.parametrize(("engine", "name", "plant"), PLANTS, ids=[f"{e}: {n}" for e, n, _ in PLANTS])
def test_a_planted_glue_bug_fails_the_readme_test(browser_ok: None, request: pytest.FixtureRequest, tmp_path: Path,
                                                  engine: str, name: str, plant: tuple[str, str, str]) -> None:
    import shutil

    from playwright.sync_api import Error as PageError
    bundle = tmp_path / "planted"
    shutil.copytree(request.getfixturevalue({"webgl": "webgl_bundle", "webgpu": "webgpu_bundle", "threejs": "three_bundle",
                                             "threejs-own": "three_bundle", "babylonjs": "babylon_bundle",
                                             "babylonjs-own": "babylon_bundle"}[engine]), bundle)
    f, old, new = plant
    text = (bundle / f).read_text()
    assert text.count(old) == 1, (name, "the plant's text is not in the glue")
    (bundle / f).write_text(text.replace(old, new))
    # An assertion of the test, or the page's own refusal (a fov that reads like radians is one).
    with pytest.raises((AssertionError, PageError)):
        _run(tmp_path, bundle, **RUNS[engine])
