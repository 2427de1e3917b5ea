"""No second scene render where the engine already has the data, as a test: each bundle README's
paths run verbatim in the user's own scene (tests/web/*_scene.js) -- three.js reading the depth the
composer's RenderPass left in a DepthTexture, Babylon.js reading its PrePassRenderer's depth (filled
by the scene's one render) -- and each fallback that renders the scene's depth itself. The AO of each
is judged against lutao's reference model on the glue's own G-buffer (test_bundle_readmes._judge),
and the scene's renders (three: renderer.render with the user's scene; Babylon: the draws of one of
the scene's meshes) are counted per frame: 1 on the engine's data, 2 on the fallback."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from . import bundle_pages as bp
from .test_bundle_readmes import REGIONS, THREE_REGIONS, _judge, _run

pytestmark = pytest.mark.timing


@pytest.fixture(scope="module")
def three_bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return bp.export(tmp_path_factory.mktemp("three"), "threejs")


@pytest.fixture(scope="module")
def babylon_bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return bp.export(tmp_path_factory.mktemp("babylon"), "babylonjs")


SCENES = {"threejs": "three_scene.js", "babylonjs": "babylon_scene.js"}


def _renders_per_frame(page: bp.Page, frames: int = 3) -> list[int]:
    page.js("lutaoTest.sceneRenders()")           # what set-up and the first frames drew
    out = []
    for _ in range(frames):
        page.step()
        out.append(page.js("lutaoTest.sceneRenders()"))
    return out


THREE_PATHS = {"main": ("", "composer", 1), "own-render": ("own-render", "own", 2)}


@pytest.mark.parametrize("path", sorted(THREE_PATHS))
def test_threejs_renders_the_scene_once_on_the_composers_depth(browser_ok: None, three_bundle: Path, tmp_path: Path,
                                                               path: str) -> None:
    block, used, renders = THREE_PATHS[path]
    page = bp.open_page(bp.page_folder(tmp_path, three_bundle, "three_scene.js", block=block))
    try:
        page.step()
        assert page.js("lutaoDebug.instances[0].depthUsed") == used
        assert _renders_per_frame(page) == [renders] * 3
        print(path, _judge(page, page.js("lutaoDebug.instances[0].contract.ssao"), 0.5, THREE_REGIONS))
    finally:
        page.close()


def test_threejs_own_render_readme_works_as_written(browser_ok: None, three_bundle: Path, tmp_path: Path) -> None:
    """The fallback block, through the README test's whole run (two frames, resize, a parameter)."""
    print(_run(tmp_path, three_bundle, scene="three_scene.js", regions=THREE_REGIONS, engine_resize=True,
               block="own-render"))


# An app with its own G-buffer pass (depth and view normals, MeshNormalMaterial's packing) hands it
# to the pass as GTAOPass takes one: the pass renders nothing of the scene itself.
APP_GBUFFER = """
import { DepthTexture, FloatType, MeshNormalMaterial, WebGLRenderTarget } from 'three';
import { EffectComposer } from 'three/addons/postprocessing/EffectComposer.js';
import { RenderPass } from 'three/addons/postprocessing/RenderPass.js';
import { LutaoAOPass } from './lutao/lutao-three.js';
const w = window.innerWidth, h = window.innerHeight;
const gbuffer = new WebGLRenderTarget(w, h, { depthTexture: new DepthTexture(w, h, FloatType) });
const normalMaterial = new MeshNormalMaterial();
const composer = new EffectComposer(renderer);
composer.addPass(new RenderPass(scene, camera));
const aoPass = new LutaoAOPass(scene, camera, w, h, { radius: 0.5 });
aoPass.setGBuffer(gbuffer.depthTexture, gbuffer.texture);
await aoPass.ready;
composer.addPass(aoPass);
renderer.setAnimationLoop(() => {
  const background = scene.background;
  scene.overrideMaterial = normalMaterial; scene.background = null;
  renderer.setRenderTarget(gbuffer); renderer.render(scene, camera); renderer.setRenderTarget(null);
  scene.overrideMaterial = null; scene.background = background;
  composer.render();
});
"""


def test_threejs_takes_the_apps_own_depth_and_normals(browser_ok: None, three_bundle: Path, tmp_path: Path) -> None:
    page = bp.open_page(bp.page_folder(tmp_path, three_bundle, "three_scene.js", code=APP_GBUFFER))
    try:
        page.step()
        assert page.js("lutaoDebug.instances[0].depthUsed") == "given"
        assert _renders_per_frame(page) == [2] * 3            # the app's G-buffer pass and its RenderPass
        print(_judge(page, page.js("lutaoDebug.instances[0].contract.ssao"), 0.5, THREE_REGIONS))
    finally:
        page.close()


def test_threejs_composer_source_without_depth_is_refused_by_name(browser_ok: None, three_bundle: Path,
                                                                 tmp_path: Path) -> None:
    from playwright.sync_api import Error as PageError
    code = bp.readme_code((three_bundle / "README.md").read_text(), "own-render").replace("depthSource: 'own'",
                                                                                          "depthSource: 'composer'")
    page = bp.open_page(bp.page_folder(tmp_path, three_bundle, "three_scene.js", code=code))
    try:
        with pytest.raises((AssertionError, PageError), match="has no depthTexture"):
            page.step()
    finally:
        page.close()


# Each a glue bug that would bring the second render back: the render count must fail on it.
RENDER_PLANTS = {
    "three.js: the composer's depth ignored": ("threejs", "lutao-three.js", "      const d = readBuffer?.depthTexture;",
                                               "      const d = null;"),
    "babylon.js: the prepass never asked for": ("babylonjs", "lutao-babylon-umd.js",
                                                "st.depthSource === 'own' ? null : scene.enablePrePassRenderer()", "null"),
}


@pytest.mark.parametrize("name", sorted(RENDER_PLANTS))
def test_a_planted_second_render_fails_the_count(browser_ok: None, request: pytest.FixtureRequest, tmp_path: Path,
                                                 name: str) -> None:
    engine, f, old, new = RENDER_PLANTS[name]
    bundle = tmp_path / "planted"
    shutil.copytree(request.getfixturevalue({"threejs": "three_bundle", "babylonjs": "babylon_bundle"}[engine]), bundle)
    text = (bundle / f).read_text()
    assert text.count(old) == 1, (name, "the plant's text is not in the glue")
    (bundle / f).write_text(text.replace(old, new))
    page = bp.open_page(bp.page_folder(tmp_path, bundle, SCENES[engine]))
    try:
        page.step()
        assert _renders_per_frame(page) != [1] * 3
    finally:
        page.close()


BABYLON_PATHS = {"main": ("", "prepass", 1), "own-render": ("own-render", "own", 2)}


@pytest.mark.parametrize("path", sorted(BABYLON_PATHS))
def test_babylonjs_renders_the_scene_once_on_its_prepass(browser_ok: None, babylon_bundle: Path, tmp_path: Path,
                                                         path: str) -> None:
    block, used, renders = BABYLON_PATHS[path]
    page = bp.open_page(bp.page_folder(tmp_path, babylon_bundle, "babylon_scene.js", block=block))
    try:
        page.step()
        assert page.js("lutaoDebug.instances[0].depthUsed") == used
        assert _renders_per_frame(page) == [renders] * 3
        print(path, _judge(page, page.js("lutaoDebug.instances[0].contract.ssao"), 0.5, REGIONS))
    finally:
        page.close()


def test_babylonjs_own_render_readme_works_as_written(browser_ok: None, babylon_bundle: Path, tmp_path: Path) -> None:
    print(_run(tmp_path, babylon_bundle, scene="babylon_scene.js", engine_resize=True, block="own-render"))
