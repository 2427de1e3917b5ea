"""three.js (0.187.0): an SSAOPass for EffectComposer and a plain renderSSAO, on the ES 3.00 programs."""

from __future__ import annotations

import json

from ..toolchain.variants import Variant
from . import bundle

THREE_VERSION = json.loads((bundle.Path(__file__).parent / "package.json").read_text())["dependencies"]["three"]

README = """# lutao AO for three.js {three} ({ssao})

`npm install three@{three}` (the version this bundle is tested with), copy this folder beside your
page as `lutao/`, and map `three` for the browser as three's own docs do:

```html
<script type="importmap">{{ "imports": {{ "three": "./node_modules/three/build/three.module.js",
  "three/addons/": "./node_modules/three/examples/jsm/" }} }}</script>
```

```js
import {{ DepthTexture, FloatType, HalfFloatType, WebGLRenderTarget }} from 'three';
import {{ EffectComposer }} from 'three/addons/postprocessing/EffectComposer.js';
import {{ RenderPass }} from 'three/addons/postprocessing/RenderPass.js';
import {{ OutputPass }} from 'three/addons/postprocessing/OutputPass.js';
import {{ LutaoAOPass }} from './lutao/lutao-three.js';
// Your renderer, scene and PerspectiveCamera, as for three's GTAOPass; radius in world units.
// The composer's target keeps the scene's depth (a float DepthTexture): one scene render a frame.
const composer = new EffectComposer(renderer, new WebGLRenderTarget(1, 1, {{ type: HalfFloatType,
  depthTexture: new DepthTexture(1, 1, FloatType) }}));
composer.setSize(window.innerWidth, window.innerHeight);
composer.addPass(new RenderPass(scene, camera));
const aoPass = new LutaoAOPass(scene, camera, window.innerWidth, window.innerHeight, {{ radius: 0.5 }});
await aoPass.ready;
composer.addPass(aoPass);          // right after the RenderPass: it reads the depth that pass left
composer.addPass(new OutputPass());
renderer.setAnimationLoop(() => composer.render());
window.addEventListener('resize', () => {{
  camera.aspect = window.innerWidth / window.innerHeight; camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  composer.setSize(window.innerWidth, window.innerHeight);      // resizes the AO pass too
}});
```

Parameters are properties, as GTAOPass's (`setParameters({{ ... }})` sets several), outputs an enum, as
GTAOPass.OUTPUT; a property the pass lacks throws, naming its own (`aoPass.samples = 16`: an error).
The AO view as is: the passes after it (bloom, OutputPass's tone mapping) off, it draws to the screen:

```js properties
aoPass.radius = 0.8;                          // world units; a value out of range throws
aoPass.output = LutaoAOPass.OUTPUT.AO;        // the AO alone; OUTPUT.COMPOSITED (default), OUTPUT.SPLIT
for (const p of composer.passes.slice(composer.passes.indexOf(aoPass) + 1)) p.enabled = false;
```

A composer target without depthTexture (three's default) works: the pass renders normals and depth
itself, one more scene render a frame (`depthSource: 'own'`; `'composer'` refuses it by name):

```js own-render
import {{ EffectComposer }} from 'three/addons/postprocessing/EffectComposer.js';
import {{ RenderPass }} from 'three/addons/postprocessing/RenderPass.js';
import {{ OutputPass }} from 'three/addons/postprocessing/OutputPass.js';
import {{ LutaoAOPass }} from './lutao/lutao-three.js';
const composer = new EffectComposer(renderer);
composer.addPass(new RenderPass(scene, camera));
const aoPass = new LutaoAOPass(scene, camera, window.innerWidth, window.innerHeight, {{ radius: 0.5, depthSource: 'own' }});
await aoPass.ready;
composer.addPass(aoPass);
composer.addPass(new OutputPass());
renderer.setAnimationLoop(() => composer.render());
window.addEventListener('resize', () => {{
  camera.aspect = window.innerWidth / window.innerHeight; camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight); composer.setSize(window.innerWidth, window.innerHeight);
}});
```

- Read from three each frame: the camera, the renderer's `reversedDepthBuffer` and `logarithmicDepthBuffer`
  (float G-buffer: no bands at far/near = 10^5). An OrthographicCamera works as it is (extents, zoom and view
  offset from its projection matrix, reversed or not); the paper's SSAO variants refuse it by name. `aoPass.depthUsed`:
  the last frame's depth ('composer', 'given', 'own'). An app's own G-buffer, as for GTAOPass: `aoPass.setGBuffer(depth,
  normals)` (normals `n * 0.5 + 0.5`, as MeshNormalMaterial; none: rebuilt from depth; 16-bit depth refused: it bands).
  `aoPass.dispose()` frees all it made; `aoPass.read(name, renderer)` gives `{{width, height, data}}` (floats, row 0 at
  the bottom); ranges: contract.json `effect.parameters`; demo.html: a small scene.
{variants}
"""


def build(b: bundle.Bundle, v: Variant) -> None:
    bundle.web(b, v, ("es300",), "lutao-three.js", "demo-three.html")
    b.add("contract.json", bundle.contract_json(b))
    b.add("package.json", bundle.package_json(b, "lutao-ao-three", "lutao-three.js", {"three": f"~{THREE_VERSION}"}))
    b.add("README.md", README.format(ssao=b.ssao, three=THREE_VERSION, variants=bundle.variants_lines(b)))
