// A user's own WebGPU scene for the README-as-test (tests/test_bundle_readmes.py): not a lutao scene.
// A ground, a wall, a box against the wall, a sphere on the ground, drawn the way WebGPU draws (its
// own row order: framebuffer row 0 at the top, the projection's y not negated) into a colour texture
// and a depth32float texture. It defines, as a user's page would, the globals the README's code uses:
// device, context, canvas, format, camera, depthTexture, colorTexture, drawScene.
const params = new URLSearchParams(location.search);
let W = Number(params.get('w') || 400), H = Number(params.get('h') || 300);
const canvas = document.createElement('canvas');
canvas.width = W; canvas.height = H;
document.body.appendChild(canvas);
const adapter = await navigator.gpu.requestAdapter();
const device = await adapter.requestDevice();
const context = canvas.getContext('webgpu');
const format = 'rgba8unorm';
context.configure({ device, format, usage: GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.COPY_SRC, alphaMode: 'opaque' });
// The depth conventions a user's scene may have (?reversed=1, ?far=1e4, ?infinite=1): the camera
// object says them, as the README tells a user to.
const REVERSED = params.get('reversed') === '1', INFINITE = params.get('infinite') === '1';
const camera = { near: 0.1, far: INFINITE ? Infinity : Number(params.get('far') || 20.0), fovY: 50 };
if (REVERSED) camera.reversedZ = true;
// An orthographic view (?ortho=1) is given by its projection's extents, as gl-matrix's ortho takes them.
const ORTHO = params.get('ortho') === '1';
// ?depth16=1: a depth16unorm depth buffer, which lutao refuses.
const DEPTH_FORMAT = params.get('depth16') === '1' ? 'depth16unorm' : 'depth32float';
if (ORTHO) Object.assign(camera, { orthographic: true, left: -3, right: 3, bottom: -2.25, top: 2.25 });
const EYE = [2.6, 1.7, 3.2], AT = [0.0, 0.5, 0.0];

function viewProj(aspect) {
  const sub = (a, b) => a.map((x, i) => x - b[i]);
  const norm = (a) => { const l = Math.hypot(...a); return a.map((x) => x / l); };
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const dot = (a, b) => a.reduce((s, x, i) => s + x * b[i], 0);
  const z = norm(sub(EYE, AT)), x = norm(cross([0, 1, 0], z)), y = cross(z, x);
  const view = [x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0, -dot(x, EYE), -dot(y, EYE), -dot(z, EYE), 1];
  const f = 1 / Math.tan((camera.fovY * Math.PI) / 360), n = camera.near, fa = camera.far;
  // WebGPU's clip space: depth 0..1, y up (no flip: the user's own convention).
  const proj = [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, fa / (n - fa), -1, 0, 0, (n * fa) / (n - fa), 0];
  if (ORTHO) {
    // Orthographic, WebGPU's [0, 1] clip depth: d = (z - n) / (f - n), reversed (f - z) / (f - n).
    const { left: l, right: r, bottom: bt, top: t } = camera;
    const [a, b] = REVERSED ? [-1 / (fa - n), fa / (fa - n)] : [1 / (fa - n), -n / (fa - n)];
    proj.splice(0, 16, 2 / (r - l), 0, 0, 0, 0, 2 / (t - bt), 0, 0, 0, 0, -a, 0, -(r + l) / (r - l), -(t + bt) / (t - bt), b, 1);
  } else if (INFINITE && REVERSED) { proj[10] = 0; proj[14] = n; }                           // d = n/z
  else if (INFINITE) { proj[10] = -1; proj[14] = -n; }                                // d = 1 - n/z
  else if (REVERSED) { proj[10] = n / (fa - n); proj[14] = (fa * n) / (fa - n); }
  const o = new Float32Array(16);
  for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) for (let k = 0; k < 4; k++) o[c * 4 + r] += proj[k * 4 + r] * view[c * 4 + k];
  return o;
}

function geometry() {
  const v = [];
  const tri = (a, b, c, n) => v.push(...a, ...n, ...b, ...n, ...c, ...n);
  const quad = (a, b, c, d, n) => { tri(a, b, c, n); tri(a, c, d, n); };
  quad([-4, 0, 4], [4, 0, 4], [4, 0, -4], [-4, 0, -4], [0, 1, 0]);
  quad([-4, 0, -1.5], [4, 0, -1.5], [4, 3, -1.5], [-4, 3, -1.5], [0, 0, 1]);
  const box = (c, s) => {
    const p = (i, j, k) => [c[0] + i * s[0], c[1] + j * s[1], c[2] + k * s[2]];
    quad(p(-1, -1, 1), p(1, -1, 1), p(1, 1, 1), p(-1, 1, 1), [0, 0, 1]);
    quad(p(1, -1, -1), p(-1, -1, -1), p(-1, 1, -1), p(1, 1, -1), [0, 0, -1]);
    quad(p(-1, 1, 1), p(1, 1, 1), p(1, 1, -1), p(-1, 1, -1), [0, 1, 0]);
    quad(p(1, -1, 1), p(1, -1, -1), p(1, 1, -1), p(1, 1, 1), [1, 0, 0]);
    quad(p(-1, -1, -1), p(-1, -1, 1), p(-1, 1, 1), p(-1, 1, -1), [-1, 0, 0]);
  };
  box([-0.9, 0.45, -1.05], [0.45, 0.45, 0.45]);
  const [cx, cy, cz, r, U, V] = [0.7, 0.5, 0.2, 0.5, 48, 24];
  const sp = (u, w) => { const th = (u / U) * 2 * Math.PI, ph = (w / V) * Math.PI;
    return [Math.sin(ph) * Math.cos(th), Math.cos(ph), Math.sin(ph) * Math.sin(th)]; };
  for (let u = 0; u < U; u++) for (let w = 0; w < V; w++) {
    const q = [sp(u, w), sp(u + 1, w), sp(u + 1, w + 1), sp(u, w + 1)];
    const pw = q.map((n) => [cx + r * n[0], cy + r * n[1], cz + r * n[2]]);
    for (const i of [0, 1, 2, 0, 2, 3]) v.push(...pw[i], ...q[i]);
  }
  return new Float32Array(v);
}

const WGSL = `
@group(0) @binding(0) var<uniform> vp: mat4x4<f32>;
struct O { @builtin(position) p: vec4<f32>, @location(0) n: vec3<f32> };
@vertex fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>) -> O { return O(vp * vec4<f32>(p, 1.0), n); }
@fragment fn fs(i: O) -> @location(0) vec4<f32> {
  let l = 0.35 + 0.65 * max(dot(normalize(i.n), normalize(vec3<f32>(0.4, 0.9, 0.5))), 0.0);
  return vec4<f32>(vec3<f32>(0.85, 0.8, 0.7) * l, 1.0); }`;
const verts = geometry();
const vbo = device.createBuffer({ size: verts.byteLength, usage: GPUBufferUsage.VERTEX | GPUBufferUsage.COPY_DST });
device.queue.writeBuffer(vbo, 0, verts);
const ubo = device.createBuffer({ size: 64, usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST });
const mod = device.createShaderModule({ code: WGSL });
const pipe = device.createRenderPipeline({ layout: 'auto',
  vertex: { module: mod, entryPoint: 'vs', buffers: [{ arrayStride: 24, attributes: [
    { format: 'float32x3', offset: 0, shaderLocation: 0 }, { format: 'float32x3', offset: 12, shaderLocation: 1 }] }] },
  fragment: { module: mod, entryPoint: 'fs', targets: [{ format: 'rgba8unorm' }] },
  depthStencil: { format: DEPTH_FORMAT, depthWriteEnabled: true, depthCompare: REVERSED ? 'greater' : 'less' }, primitive: { topology: 'triangle-list' } });
const bind = device.createBindGroup({ layout: pipe.getBindGroupLayout(0), entries: [{ binding: 0, resource: { buffer: ubo } }] });

let colorTexture, depthTexture;
function makeTargets() {
  colorTexture?.destroy(); depthTexture?.destroy();
  const usage = GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.TEXTURE_BINDING | GPUTextureUsage.COPY_SRC;
  colorTexture = device.createTexture({ size: [W, H], format: 'rgba8unorm', usage });
  depthTexture = device.createTexture({ size: [W, H], format: DEPTH_FORMAT, usage: GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.TEXTURE_BINDING });
  window.colorTexture = colorTexture; window.depthTexture = depthTexture;
}
makeTargets();

function drawScene() {
  device.queue.writeBuffer(ubo, 0, viewProj(W / H));
  const enc = device.createCommandEncoder();
  const pass = enc.beginRenderPass({
    colorAttachments: [{ view: colorTexture.createView(), loadOp: 'clear', storeOp: 'store', clearValue: [0.3, 0.45, 0.7, 1] }],
    depthStencilAttachment: { view: depthTexture.createView(), depthLoadOp: 'clear', depthStoreOp: 'store', depthClearValue: REVERSED ? 0 : 1 } });
  pass.setPipeline(pipe); pass.setBindGroup(0, bind); pass.setVertexBuffer(0, vbo);
  pass.draw(verts.length / 6);
  pass.end();
  device.queue.submit([enc.finish()]);
}

async function readTexture(tex, w, h) {
  const bpr = Math.ceil((w * 4) / 256) * 256;
  const buf = device.createBuffer({ size: bpr * h, usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ });
  const enc = device.createCommandEncoder();
  enc.copyTextureToBuffer({ texture: tex }, { buffer: buf, bytesPerRow: bpr }, [w, h]);
  device.queue.submit([enc.finish()]);
  await buf.mapAsync(GPUMapMode.READ);
  const src = new Uint8Array(buf.getMappedRange());
  // Returned bottom row first, as every lutao image is (WebGPU's memory is top row first).
  const out = new Uint8Array(w * h * 4);
  for (let y = 0; y < h; y++) out.set(src.subarray((h - 1 - y) * bpr, (h - 1 - y) * bpr + w * 4), y * w * 4);
  buf.unmap(); buf.destroy();
  return { width: w, height: h, data: Array.from(out) };
}

// The canvas's current texture is gone after each frame is presented: the frame is copied here.
let lastFrame = null;
const pending = [];
window.requestAnimationFrame = (cb) => { pending.push(cb); return pending.length; };
window.lutaoTest = {
  // far: the G-buffer's depth unit (the AO's far: 10^4 x near with an infinite far plane).
  camera: { ...camera, far: INFINITE ? camera.near * 1e4 : camera.far, eye: EYE, at: AT },
  pending: () => pending.length,
  async step() {
    const cbs = pending.splice(0);
    for (const cb of cbs) cb(performance.now());
    const cur = context.getCurrentTexture();
    lastFrame = device.createTexture({ size: [W, H], format: 'rgba8unorm', usage: GPUTextureUsage.COPY_DST | GPUTextureUsage.COPY_SRC });
    const enc = device.createCommandEncoder();
    enc.copyTextureToTexture({ texture: cur }, { texture: lastFrame }, [W, H]);
    device.queue.submit([enc.finish()]);
    await device.queue.onSubmittedWorkDone();
    return cbs.length;
  },
  resize(w, h) { W = w; H = h; canvas.width = w; canvas.height = h; makeTargets(); window.dispatchEvent(new Event('resize')); },
  pixels: () => readTexture(lastFrame, W, H),
  color: () => readTexture(colorTexture, W, H),
  error: () => 0,
};
device.addEventListener('uncapturederror', (e) => { console.error('WebGPU: ' + e.error.message); });
// The effects the page made: the recorder the page's import map puts in front of the bundle fills it.
window.lutaoDebug = { instances: [] };
Object.assign(window, { device, context, canvas, format, camera, drawScene });
