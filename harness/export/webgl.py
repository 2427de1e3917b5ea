"""WebGL 1 (GLSL ES 1.00) and WebGL 2 (GLSL ES 3.00): the dependency-free module lutao-webgl.js."""

from __future__ import annotations

from ..toolchain.variants import Variant
from . import bundle

README = """# lutao AO for WebGL 2 and WebGL 1 ({ssao})

Copy this folder beside your page as `lutao/` (or `npm install` it: package.json). No dependencies.

```js
import {{ createLutaoAO }} from './lutao/lutao-webgl.js';
// Once, with your WebGL 2 (or WebGL 1) context; parameters in world units.
const ao = await createLutaoAO(gl, {{ width: canvas.width, height: canvas.height, radius: 0.5 }});
```

```js
// Each frame: draw your scene into a framebuffer with a depth texture (`depthTexture`) and a
// colour texture (`colorTexture`); `camera` is {{ near, far, fovY }}, fovY in degrees.
function frame() {{
  drawScene();
  ao.render(depthTexture, camera, {{ color: colorTexture }});   // AO composited onto the canvas
  requestAnimationFrame(frame);
}}
requestAnimationFrame(frame);
window.addEventListener('resize', () => ao.resize(canvas.width, canvas.height));
```

An orthographic view: `camera` gives your projection's extents (world units, as
`mat4.ortho(out, left, right, bottom, top, near, far)` takes them) instead of `fovY`; the rest as above.

```js orthographic
const camera = {{ near: 0.1, far: 20, orthographic: true, left: -3, right: 3, bottom: -2.25, top: 2.25 }};
```

- `depthTexture`: your framebuffer's depth texture (DEPTH_COMPONENT24/32F; WebGL 1:
  WEBGL_depth_texture with UNSIGNED_INT); remake it on resize. A 16-bit one (DEPTH_COMPONENT16,
  UNSIGNED_SHORT) is refused with the depth step it costs (z^2 / near / 65536: 0.061 world units at
  far 20, near 0.1; bands and contours). `camera` may say `fovYRadians` instead of `fovY`, and its
  depth conventions (or give them to `createLutaoAO`): `reversedZ: true` (cleared to 0; with or
  without EXT_clip_control), `far: Infinity` (AO reaches `aoFar`, default 10^4 x near),
  `logarithmic: true` (log2(1 + z) / log2(1 + far)), `orthographic: true` with your projection's
  `left, right, bottom, top` (world units, as `mat4.ortho` takes them) instead of `fovY` (linear
  depth, reversed or not). Refused by name: reversed Z on WebGL 1; an orthographic camera with the
  paper's SSAO variants. The sky stays AO = 1; the G-buffer is float where the context renders
  float (no depth bands at far/near = 10^5).
- `ao.setParameters({{ radius, intensity, bias, blur, scale, output, split }})` any time; ranges in
  contract.json `effect.parameters`. `output`: 'composited', 'ao' (AO alone) or 'split'.
- `render(depth, camera, {{ color, normal, target }})`: `normal` (view normals x 0.5 + 0.5) sharpens
  edges; `target` a framebuffer (null: the canvas). Every GL state it touches is restored.
  `ao.read('ao_blurred')` returns the AO itself (floats, row 0 = bottom).
- The variant in this bundle and what the others cost: see VARIANTS below (`lutao export --variant`).
{variants}
- demo.html runs all of it on a small scene.
"""


def build(b: bundle.Bundle, v: Variant) -> None:
    bundle.web(b, v, ("es100", "es300"), "lutao-webgl.js", "demo-webgl.html")
    b.add("contract.json", bundle.contract_json(b))
    b.add("package.json", bundle.package_json(b, "lutao-ao-webgl", "lutao-webgl.js"))
    b.add("README.md", README.format(ssao=b.ssao, variants=bundle.variants_lines(b)))
