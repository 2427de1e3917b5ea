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
// The composer's target keeps the scene's depth (a float DepthTexture): the AO reads it, and the
// scene is rendered once a frame.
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
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  composer.setSize(window.innerWidth, window.innerHeight);      // resizes the AO pass too
}});
```

A composer whose target has no depthTexture (three's default) still works: the pass then renders
the scene's normals and depth itself, one more scene render a frame (`depthSource: 'own'` asks for
that path; `'composer'` refuses a target without depth by name):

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
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  composer.setSize(window.innerWidth, window.innerHeight);
}});
```

- Read from three each frame: the camera, the renderer's `reversedDepthBuffer` and
  `logarithmicDepthBuffer` (float G-buffer: no bands at far/near = 10^5); an OrthographicCamera is
  refused by name. `aoPass.depthUsed` says which depth the last frame used ('composer', 'given',
  'own'). An app with its own G-buffer gives it as for GTAOPass: `aoPass.setGBuffer(depthTexture,
  normalTexture)` (view normals packed `n * 0.5 + 0.5`, as MeshNormalMaterial writes them; without
  one, normals are rebuilt from depth; a 16-bit depth texture is refused: it bands). The own render
  draws view normals (`normals: false`: from depth). `setParameters` or `aoPass.radius = ...` any
  time (contract.json `effect.parameters`). OutputPass encodes the linear composite: the 'ao' view
  looks lighter than the AO values (`aoPass.read('ao_blurred', renderer)` gives those).
{variants}
- demo.html runs it on a small scene.
"""


def build(b: bundle.Bundle, v: Variant) -> None:
    bundle.web(b, v, ("es300",), "lutao-three.js", "demo-three.html")
    b.add("contract.json", bundle.contract_json(b))
    b.add("package.json", bundle.package_json(b, "lutao-ao-three", "lutao-three.js", {"three": f"~{THREE_VERSION}"}))
    b.add("README.md", README.format(ssao=b.ssao, three=THREE_VERSION, variants=bundle.variants_lines(b)))
