"""Babylon.js (9.35.0): a post-process render pipeline on the GLSL ES 1.00 programs (Babylon converts them
for WebGL 2), importing the @babylonjs/core ES modules; lutao-babylon-umd.js for the babylonjs script-tag build."""

from __future__ import annotations

import json

from ..toolchain.variants import Variant
from . import babylon_wgsl, bundle

_DEPS = json.loads((bundle.Path(__file__).parent / "package.json").read_text())["dependencies"]
# The ES modules the bundle imports; the UMD build (the peers, the one-program runner) is the same release.
BABYLON_VERSION = _DEPS["@babylonjs/core"]

README = """# lutao AO for Babylon.js {babylon} ({ssao})

`npm install @babylonjs/core@{babylon}` (the version this bundle is tested with) and copy this folder
beside your page as `lutao/`. It imports Babylon's ES modules (`@babylonjs/core/...`, public API
only, no globals): a bundler (Vite, webpack) resolves them; a page without one maps them:

```html
<script type="importmap">{{ "imports": {{ "@babylonjs/core": "./node_modules/@babylonjs/core/index.js",
  "@babylonjs/core/": "./node_modules/@babylonjs/core/" }} }}</script>
```

```js
import {{ LutaoAORenderingPipeline }} from './lutao/lutao-babylon.js';
// Your engine, scene and camera, as for Babylon's SSAO2RenderingPipeline; radius in world units.
const ao = new LutaoAORenderingPipeline('lutaoAO', scene, camera, {{ radius: 0.5 }});
await ao.ready;
await scene.whenReadyAsync();          // every material compiled: the first frame is complete
engine.runRenderLoop(() => scene.render());
window.addEventListener('resize', () => engine.resize());
```

Parameters are properties, as SSAO2's are (`ao.setParameters({{ ... }})` sets several at once); the
output modes are an enum, as three's GTAOPass.OUTPUT; a property it does not have throws, naming
the ones it has (`ao.totalStrength = 3`, SSAO2's name, is an error, not a silent no-op):

```js properties
ao.radius = 0.8;                                  // world units; a value out of range throws
ao.output = LutaoAORenderingPipeline.OUTPUT.AO;   // the AO alone; OUTPUT.COMPOSITED (default), OUTPUT.SPLIT
```

- It reads the scene's depth from the scene's PrePassRenderer (turned on by the pipeline, as
  SSAO2RenderingPipeline does: its screen-space depth, 32-bit float, filled by the scene's one
  render; materials without prepass support, such as a plain ShaderMaterial, are not in it), runs
  the G-buffer, the AO, the blur and the composite as post-processes of the camera, reads the fov
  in radians. `ao.depthUsed` says which depth it uses ('prepass' or 'own'). Where there is no
  prepass (WebGL 1) it renders the scene's depth itself, one more render of the scene a frame;
  `depthSource: 'own'` asks for that path, `'prepass'` refuses an engine without one by name:

```js own-render
import {{ LutaoAORenderingPipeline }} from './lutao/lutao-babylon.js';
const ao = new LutaoAORenderingPipeline('lutaoAO', scene, camera, {{ radius: 0.5, depthSource: 'own' }});
await ao.ready;
await scene.whenReadyAsync();
engine.runRenderLoop(() => scene.render());
window.addEventListener('resize', () => engine.resize());
```

- Depth conventions are read from Babylon: `engine.useReverseDepthBuffer`, `camera.maxZ = 0` (an
  infinite far plane: AO reaches 10^4 x minZ), maxZ up to 10^5 x minZ without bands (the G-buffer is
  float); an orthographic camera (`camera.mode = Camera.ORTHOGRAPHIC_CAMERA`, its extents read from its
  projection matrix, orthoLeft..orthoTop or the render size), reversed or not, gets its own AO
  (linear depth, a radius the same at every depth); the paper's SSAO variants refuse it by name.
- Parameters: radius, intensity, bias, blur, scale, output, split (ranges in contract.json
  `effect.parameters`). `ao.dispose()` frees every GPU resource it made; the scene renders on.
- The AO view is the pipeline's last step: a pipeline made after it (DefaultRenderingPipeline's tone
  mapping, bloom) changes it. To see the AO as is, make lutao's pipeline after the others.
{variants}
- `await ao.read('ao_blurred')` gives the AO itself (floats, row 0 = bottom). One program alone:
  `createPostProcess` / `createEffect` (lutao-babylon.d.ts). The `babylonjs` script-tag build:
  `lutaoBabylon(BABYLON)` from lutao-babylon-umd.js gives the same classes.
"""


def build(b: bundle.Bundle, v: Variant) -> None:
    bundle.web(b, v, ("es100", "wgsl"), "lutao-babylon.js")
    bundle.copy_web(b, "lutao-babylon-umd.js")
    for p in b.programs.values():
        if p["language"] != "wgsl":
            continue
        # Babylon's WGSL dialect: the same program, rewritten (babylon_wgsl.py); Babylon's own quad.
        frag = p["stages"]["fragment"]["file"]
        b.files[frag] = babylon_wgsl.fragment(str(b.files[frag]), frag)
        b.files.pop(p["stages"]["vertex"]["file"], None)
        p["stages"]["vertex"]["file"] = "shaders/fullscreen.babylon.wgsl"
        p["babylon"] = {"uniforms": "uniform <member>: <type>; read as uniforms.<member>",
                        "samplers": "<texture>Sampler", "bindings": "assigned by Babylon"}
    b.add("shaders/fullscreen.babylon.wgsl", babylon_wgsl.VERTEX)
    b.add("contract.json", bundle.contract_json(b))
    b.add("package.json", bundle.package_json(b, "lutao-ao-babylon", "lutao-babylon.js", {"@babylonjs/core": f"~{BABYLON_VERSION}"},
                                                    {"./umd": "lutao-babylon-umd.js"}))
    b.add("README.md", README.format(ssao=b.ssao, babylon=BABYLON_VERSION, variants=bundle.variants_lines(b)))
