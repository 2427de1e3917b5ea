"""WebGPU (WGSL): the dependency-free module lutao-webgpu.js."""

from __future__ import annotations

from ..toolchain.variants import Variant
from . import bundle

README = """# lutao AO for WebGPU ({ssao})

Copy this folder beside your page as `lutao/` (or `npm install` it: package.json). No dependencies.

```js
import {{ createLutaoAO }} from './lutao/lutao-webgpu.js';
// Once, with your device; `format` is your canvas's (navigator.gpu.getPreferredCanvasFormat()).
const ao = await createLutaoAO(device, {{ width: canvas.width, height: canvas.height, format, radius: 0.5 }});
```

```js
// Each frame: draw your scene into a colour texture and a depth32float texture (both with
// TEXTURE_BINDING usage), as WebGPU draws: `camera` is {{ near, far, fovY }}, fovY in degrees.
function frame() {{
  drawScene();
  ao.render(depthTexture, camera, {{ color: colorTexture, target: context.getCurrentTexture() }});
  requestAnimationFrame(frame);
}}
requestAnimationFrame(frame);
window.addEventListener('resize', () => ao.resize(canvas.width, canvas.height));
```

An orthographic view: `camera` gives your projection's extents (world units) instead of `fovY`
(`reversedZ: true` beside them for a reversed one); the rest as above.

```js orthographic
const camera = {{ near: 0.1, far: 20, orthographic: true, left: -3, right: 3, bottom: -2.25, top: 2.25 }};
```

- Row order is handled: your textures and your frame stay in WebGPU's order (top row first).
- Reversed Z (depthCompare 'greater', cleared to 0): `reversedZ: true` in `camera` (or in the
  options of `createLutaoAO`). `far: Infinity` for an infinite far plane (AO then reaches
  `camera.aoFar`, default 10^4 x near); `logarithmic: true` for log2(1 + z) / log2(1 + far) depth.
  `orthographic: true` with your projection's `left, right, bottom, top` (world units) instead of
  `fovY` (linear depth, reversed or not; the paper's SSAO variants refuse it by name). The sky (the
  cleared depth) stays AO = 1; the G-buffer is rgba32float, full precision at far/near = 10^5;
  depth16unorm is refused with the depth step it costs (use depth24plus or depth32float).
- `ao.setParameters({{ radius, intensity, bias, blur, scale, output, split }})` any time; ranges in
  contract.json `effect.parameters`. `render(..., {{ encoder }})` records into your command encoder.
{variants}
- demo.html runs the passes one by one (`createPass`) on a small scene.
"""


def build(b: bundle.Bundle, v: Variant) -> None:
    bundle.web(b, v, ("wgsl",), "lutao-webgpu.js", "demo-webgpu.html")
    b.add("contract.json", bundle.contract_json(b))
    b.add("package.json", bundle.package_json(b, "lutao-ao-webgpu", "lutao-webgpu.js"))
    b.add("README.md", README.format(ssao=b.ssao, variants=bundle.variants_lines(b)))
