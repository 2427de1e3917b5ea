"""dispose() frees every GPU resource the effect made, as a test: in the user's own scene, the WebGL
context's create*/delete* calls are wrapped and the live textures, buffers, programs, framebuffers
and renderbuffers counted before the effect is made, while it draws, and after `dispose()` (three.js:
the pass taken out of the composer; Babylon.js: the pipeline disposed while the scene keeps
rendering). One effect is made, drawn and disposed first (the engine's own shared state, such as
the composer's second buffer, then exists), then a second: the counts after it must be the counts
before it -- nothing grows per instance, and no global of the page's is added; a planted leak
fails it."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from . import bundle_pages as bp

pytestmark = pytest.mark.timing

# Counts of live GL objects by kind on `gl`, kept in window.lutaoLive.
COUNTER = """
const KINDS = ['Texture', 'Buffer', 'Program', 'Framebuffer', 'Renderbuffer', 'VertexArray'];
const live = Object.fromEntries(KINDS.map((k) => [k, 0]));
for (const k of KINDS) {
  const make = gl[`create${k}`].bind(gl), drop = gl[`delete${k}`].bind(gl);
  gl[`create${k}`] = (...a) => { const o = make(...a); if (o) live[k]++; return o; };
  gl[`delete${k}`] = (o) => { if (o) live[k]--; return drop(o); };
}
const snap = () => ({ ...live });
"""

THREE = """
import { EffectComposer } from 'three/addons/postprocessing/EffectComposer.js';
import { RenderPass } from 'three/addons/postprocessing/RenderPass.js';
import { DepthTexture, FloatType, HalfFloatType, WebGLRenderTarget } from 'three';
import { LutaoAOPass } from './lutao/lutao-three.js';
const gl = renderer.getContext();
""" + COUNTER + """
const composer = new EffectComposer(renderer, new WebGLRenderTarget(1, 1, { type: HalfFloatType,
  depthTexture: new DepthTexture(1, 1, FloatType) }));
composer.setSize(window.innerWidth, window.innerHeight);
composer.addPass(new RenderPass(scene, camera));
composer.render();
async function cycle() {
  const aoPass = new LutaoAOPass(scene, camera, window.innerWidth, window.innerHeight, { radius: 0.5, SOURCE });
  await aoPass.ready;
  composer.addPass(aoPass);
  composer.render(); composer.render();
  aoPass.setParameters({ scale: 0.5 }); composer.render();
  const during = snap();
  composer.removePass(aoPass);
  aoPass.dispose();
  composer.render();
  return during;
}
const initial = snap();
await cycle();
const before = snap();
const globals = new Set(Object.keys(globalThis));
const during = await cycle();
window.lutaoLive = { initial, before, during, after: snap(), globalsAdded: Object.keys(globalThis).filter((k) => !globals.has(k)) };
renderer.setAnimationLoop(() => composer.render());
"""

BABYLON = """
import { LutaoAORenderingPipeline } from './lutao/lutao-babylon.js';
const gl = canvas.getContext('webgl2');        // the engine's own context
""" + COUNTER + """
await scene.whenReadyAsync();
scene.render();
async function cycle() {
  const ao = new LutaoAORenderingPipeline('lutaoAO', scene, camera, { radius: 0.5, SOURCE });
  await ao.ready;
  await scene.whenReadyAsync();
  scene.render(); scene.render();
  ao.setParameters({ scale: 0.5 }); scene.render();
  const during = snap();
  ao.dispose();
  scene.render();
  return during;
}
const initial = snap();
await cycle();
const before = snap();
const globals = new Set(Object.keys(globalThis));
const during = await cycle();
window.lutaoLive = { initial, before, during, after: snap(), globalsAdded: Object.keys(globalThis).filter((k) => !globals.has(k)) };
engine.runRenderLoop(() => scene.render());
"""

CASES = {"three.js, the composer's depth": ("threejs", THREE, "depthSource: 'auto'"),
         "three.js, its own render": ("threejs", THREE, "depthSource: 'own'"),
         "babylon.js, the prepass": ("babylonjs", BABYLON, "depthSource: 'auto'"),
         "babylon.js, its own depth render": ("babylonjs", BABYLON, "depthSource: 'own'")}
SCENES = {"threejs": "three_scene.js", "babylonjs": "babylon_scene.js"}


@pytest.fixture(scope="module")
def bundles(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("dispose")
    return {e: bp.export(tmp, e) for e in SCENES}


def _live(tmp_path: Path, bundle: Path, engine: str, code: str) -> dict:
    page = bp.open_page(bp.page_folder(tmp_path, bundle, SCENES[engine], code=code))
    try:
        page.page.wait_for_function("window.lutaoLive !== undefined", timeout=60_000, polling=50)
        page.check_errors()
        return page.js("window.lutaoLive")
    finally:
        page.close()


@pytest.mark.parametrize("case", sorted(CASES))
def test_dispose_frees_every_gpu_resource_the_effect_made(browser_ok: None, bundles: dict[str, Path], tmp_path: Path,
                                                          case: str) -> None:
    engine, code, source = CASES[case]
    live = _live(tmp_path, bundles[engine], engine, code.replace("SOURCE", source))
    print(case, live)
    assert live["during"]["Texture"] > live["before"]["Texture"], live      # the count sees the effect
    globals_added = live.pop("globalsAdded")
    assert live["after"] == live["before"], live
    # Nothing of the instance stays behind on the page either: no global made per instance.
    assert globals_added == [], globals_added


PLANTS = {
    "three.js: the LUT and noise textures kept": ("threejs", "lutao-three.js", "    for (const t of this.uploaded) t.dispose();\n",
                                                  "auto"),
    "babylon.js: the post-processes kept": ("babylonjs", "lutao-babylon-umd.js", "      pp.dispose();\n", "auto"),
    "babylon.js: the LUT and noise kept": ("babylonjs", "lutao-babylon-umd.js", "        uploads.dispose();\n", "auto"),
}


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_a_planted_leak_fails_the_count(browser_ok: None, bundles: dict[str, Path], tmp_path: Path, name: str) -> None:
    engine, f, line, source = PLANTS[name]
    bundle = tmp_path / "planted"
    shutil.copytree(bundles[engine], bundle)
    text = (bundle / f).read_text()
    assert text.count(line) == 1, name
    (bundle / f).write_text(text.replace(line, ""))
    code = {"threejs": THREE, "babylonjs": BABYLON}[engine].replace("SOURCE", f"depthSource: '{source}'")
    live = _live(tmp_path, bundle, engine, code)
    live.pop("globalsAdded")
    assert live["after"] != live["before"], live
