// A user's own raw-WebGL scene for the README-as-test (tests/test_bundle_readmes.py): not a lutao
// scene. A ground, a wall, a box against the wall, a sphere on the ground; drawn with the scene's own
// VAO into a framebuffer whose depth is `depthTexture` and colour `colorTexture`. It defines, as a
// user's page would, the globals the README's code uses: gl, canvas, camera, depthTexture,
// colorTexture, drawScene. requestAnimationFrame is stepped by the test (window.lutaoTest.step).
const params = new URLSearchParams(location.search);
const W = Number(params.get('w') || 400), H = Number(params.get('h') || 300);
const canvas = document.createElement('canvas');
canvas.width = W; canvas.height = H;
document.body.appendChild(canvas);
const wantGL1 = params.get('gl') === '1';
const gl = wantGL1 ? canvas.getContext('webgl', { preserveDrawingBuffer: true, antialias: false })
                   : canvas.getContext('webgl2', { preserveDrawingBuffer: true, antialias: false });
const gl2 = !wantGL1;
// The depth conventions a user's scene may have (?reversed=1, ?far=1e4, ?infinite=1, ?ortho=1): the
// camera object says them, as the README tells a user to.
const REVERSED = params.get('reversed') === '1', INFINITE = params.get('infinite') === '1';
const DEPTH16 = params.get('depth16') === '1';
const camera = { near: 0.1, far: INFINITE ? Infinity : Number(params.get('far') || 20.0), fovY: 50 };
if (REVERSED) camera.reversedZ = true;
// An orthographic view (?ortho=1) is given by its projection's extents, as gl-matrix's ortho takes them.
const ORTHO = params.get('ortho') === '1';
if (ORTHO) Object.assign(camera, { orthographic: true, left: -3, right: 3, bottom: -2.25, top: 2.25 });
// EXT_clip_control: WebGPU's [0, 1] clip depth in WebGL 2, where a reversed float depth buffer keeps
// its precision; without it the reversed projection is written for [-1, 1].
const clip = REVERSED && gl2 ? gl.getExtension('EXT_clip_control') : null;
if (clip) clip.clipControlEXT(clip.LOWER_LEFT_EXT, clip.ZERO_TO_ONE_EXT);
const EYE = [2.6, 1.7, 3.2], AT = [0.0, 0.5, 0.0];

function mul(a, b) {
  const o = new Float32Array(16);
  for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
    let s = 0; for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k]; o[c * 4 + r] = s;
  }
  return o;
}
// An orthographic projection whose window depth is d = a z + b (z the view distance): (z - n) / (f - n),
// reversed (f - z) / (f - n); clip depth is d itself with EXT_clip_control's [0, 1], else 2 d - 1.
function ortho(n, f) {
  const [a, b] = REVERSED ? [-1 / (f - n), f / (f - n)] : [1 / (f - n), -n / (f - n)];
  const [c, d] = clip ? [-a, b] : [-2 * a, 2 * b - 1];
  const { left: l, right: r, bottom: bt, top: t } = camera;
  return [2 / (r - l), 0, 0, 0, 0, 2 / (t - bt), 0, 0, 0, 0, c, 0, -(r + l) / (r - l), -(t + bt) / (t - bt), d, 1];
}
function viewProj(aspect) {
  const sub = (a, b) => a.map((x, i) => x - b[i]);
  const norm = (a) => { const l = Math.hypot(...a); return a.map((x) => x / l); };
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const dot = (a, b) => a.reduce((s, x, i) => s + x * b[i], 0);
  const z = norm(sub(EYE, AT)), x = norm(cross([0, 1, 0], z)), y = cross(z, x);
  const view = [x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0, -dot(x, EYE), -dot(y, EYE), -dot(z, EYE), 1];
  const f = 1 / Math.tan((camera.fovY * Math.PI) / 360), n = camera.near, fa = camera.far;
  const proj = [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (fa + n) / (n - fa), -1, 0, 0, (2 * fa * n) / (n - fa), 0];
  if (ORTHO) return mul(ortho(n, fa), view);
  if (INFINITE && !REVERSED) { proj[10] = -1; proj[14] = -2 * n; }                   // d = 1 - n/z
  else if (INFINITE && clip) { proj[10] = 0; proj[14] = n; }                         // d = n/z
  else if (INFINITE) { proj[10] = 1; proj[14] = 2 * n; }                             // [-1, 1]: d = n/z
  else if (REVERSED && clip) { proj[10] = n / (fa - n); proj[14] = (fa * n) / (fa - n); }
  else if (REVERSED) { proj[10] = -proj[10]; proj[14] = -proj[14]; }                 // d = 1 - standard d
  return mul(proj, view);
}

// Positions and normals of the scene as one triangle list.
function geometry() {
  const p = [], nrm = [];
  const tri = (a, b, c, n) => { p.push(...a, ...b, ...c); nrm.push(...n, ...n, ...n); };
  const quad = (a, b, c, d, n) => { tri(a, b, c, n); tri(a, c, d, n); };
  quad([-4, 0, 4], [4, 0, 4], [4, 0, -4], [-4, 0, -4], [0, 1, 0]);                 // ground
  quad([-4, 0, -1.5], [4, 0, -1.5], [4, 3, -1.5], [-4, 3, -1.5], [0, 0, 1]);       // wall
  const box = (c, s) => {
    const v = (i, j, k) => [c[0] + i * s[0], c[1] + j * s[1], c[2] + k * s[2]];
    quad(v(-1, -1, 1), v(1, -1, 1), v(1, 1, 1), v(-1, 1, 1), [0, 0, 1]);
    quad(v(1, -1, -1), v(-1, -1, -1), v(-1, 1, -1), v(1, 1, -1), [0, 0, -1]);
    quad(v(-1, 1, 1), v(1, 1, 1), v(1, 1, -1), v(-1, 1, -1), [0, 1, 0]);
    quad(v(1, -1, 1), v(1, -1, -1), v(1, 1, -1), v(1, 1, 1), [1, 0, 0]);
    quad(v(-1, -1, -1), v(-1, -1, 1), v(-1, 1, 1), v(-1, 1, -1), [-1, 0, 0]);
  };
  box([-0.9, 0.45, -1.05], [0.45, 0.45, 0.45]);
  const [cx, cy, cz, r, U, V] = [0.7, 0.5, 0.2, 0.5, 48, 24];
  const sp = (u, v) => { const th = (u / U) * 2 * Math.PI, ph = (v / V) * Math.PI;
    return [Math.sin(ph) * Math.cos(th), Math.cos(ph), Math.sin(ph) * Math.sin(th)]; };
  for (let u = 0; u < U; u++) for (let v = 0; v < V; v++) {
    const q = [sp(u, v), sp(u + 1, v), sp(u + 1, v + 1), sp(u, v + 1)];
    const w = q.map((n) => [cx + r * n[0], cy + r * n[1], cz + r * n[2]]);
    p.push(...w[0], ...w[1], ...w[2], ...w[0], ...w[2], ...w[3]);
    nrm.push(...q[0], ...q[1], ...q[2], ...q[0], ...q[2], ...q[3]);
  }
  return { p: new Float32Array(p), n: new Float32Array(nrm) };
}

const VS = `attribute vec3 p; attribute vec3 n; uniform mat4 vp; varying vec3 vn;
void main() { vn = n; gl_Position = vp * vec4(p, 1.0); }`;
const FS = `precision mediump float; varying vec3 vn;
void main() { float l = 0.35 + 0.65 * max(dot(normalize(vn), normalize(vec3(0.4, 0.9, 0.5))), 0.0);
  gl_FragColor = vec4(vec3(0.85, 0.8, 0.7) * l, 1.0); }`;
function shader(type, src) { const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s); return s; }
const prog = gl.createProgram();
gl.attachShader(prog, shader(gl.VERTEX_SHADER, VS));
gl.attachShader(prog, shader(gl.FRAGMENT_SHADER, FS));
gl.bindAttribLocation(prog, 0, 'p');
gl.bindAttribLocation(prog, 1, 'n');
gl.linkProgram(prog);
const geo = geometry();
// The scene's own VAO (WebGL 2), left bound after each draw, as engines leave theirs.
const vao = gl2 ? gl.createVertexArray() : null;
if (vao) gl.bindVertexArray(vao);
const bufP = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, bufP); gl.bufferData(gl.ARRAY_BUFFER, geo.p, gl.STATIC_DRAW);
gl.enableVertexAttribArray(0); gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
const bufN = gl.createBuffer(); gl.bindBuffer(gl.ARRAY_BUFFER, bufN); gl.bufferData(gl.ARRAY_BUFFER, geo.n, gl.STATIC_DRAW);
gl.enableVertexAttribArray(1); gl.vertexAttribPointer(1, 3, gl.FLOAT, false, 0, 0);

let fbo = null, colorTexture = null, depthTexture = null, size = [W, H];
function makeTargets(w, h) {
  if (fbo) { gl.deleteFramebuffer(fbo); gl.deleteTexture(colorTexture); gl.deleteTexture(depthTexture); }
  const tex = () => { const t = gl.createTexture(); gl.bindTexture(gl.TEXTURE_2D, t);
    for (const [k, v] of [[gl.TEXTURE_MIN_FILTER, gl.NEAREST], [gl.TEXTURE_MAG_FILTER, gl.NEAREST],
                          [gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE], [gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE]]) gl.texParameteri(gl.TEXTURE_2D, k, v);
    return t; };
  colorTexture = tex();
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, w, h, 0, gl.RGBA, gl.UNSIGNED_BYTE, null);
  depthTexture = tex();
  // ?depth16=1: a 16-bit depth texture (DEPTH_COMPONENT16; WebGL 1: UNSIGNED_SHORT), which lutao refuses.
  if (gl2 && DEPTH16) gl.texImage2D(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT16, w, h, 0, gl.DEPTH_COMPONENT, gl.UNSIGNED_SHORT, null);
  else if (gl2 && REVERSED) gl.texImage2D(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT32F, w, h, 0, gl.DEPTH_COMPONENT, gl.FLOAT, null);
  else if (gl2) gl.texImage2D(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT24, w, h, 0, gl.DEPTH_COMPONENT, gl.UNSIGNED_INT, null);
  else { gl.getExtension('WEBGL_depth_texture');
         gl.texImage2D(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT, w, h, 0, gl.DEPTH_COMPONENT, DEPTH16 ? gl.UNSIGNED_SHORT : gl.UNSIGNED_INT, null); }
  fbo = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, colorTexture, 0);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.TEXTURE_2D, depthTexture, 0);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  window.depthTexture = depthTexture; window.colorTexture = colorTexture;
}
makeTargets(W, H);

function drawScene() {
  gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
  gl.viewport(0, 0, size[0], size[1]);
  gl.enable(gl.DEPTH_TEST);
  gl.depthFunc(REVERSED ? gl.GREATER : gl.LESS);
  gl.clearDepth(REVERSED ? 0.0 : 1.0);
  gl.clearColor(0.3, 0.45, 0.7, 1.0);
  gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
  gl.useProgram(prog);
  gl.uniformMatrix4fv(gl.getUniformLocation(prog, 'vp'), false, viewProj(size[0] / size[1]));
  // WebGL 2: the VAO bound at set-up is relied on, never bound again -- as many pages do.
  if (!vao) {
    gl.bindBuffer(gl.ARRAY_BUFFER, bufP); gl.enableVertexAttribArray(0); gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ARRAY_BUFFER, bufN); gl.enableVertexAttribArray(1); gl.vertexAttribPointer(1, 3, gl.FLOAT, false, 0, 0);
  }
  gl.drawArrays(gl.TRIANGLES, 0, geo.p.length / 3);
  gl.disable(gl.DEPTH_TEST);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
}

// The test's hooks: animation frames one at a time, a resize like a window's, the pixels.
const pending = [];
window.requestAnimationFrame = (cb) => { pending.push(cb); return pending.length; };
window.lutaoTest = {
  // far: the G-buffer's depth unit (the AO's far: 10^4 x near with an infinite far plane).
  camera: { ...camera, far: INFINITE ? camera.near * 1e4 : camera.far, eye: EYE, at: AT, clipControl: !!clip },
  pending: () => pending.length,
  color() { const px = new Uint8Array(size[0] * size[1] * 4);
    gl.bindFramebuffer(gl.FRAMEBUFFER, fbo); gl.readPixels(0, 0, size[0], size[1], gl.RGBA, gl.UNSIGNED_BYTE, px);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    return { width: size[0], height: size[1], data: Array.from(px) }; },
  step() { const cbs = pending.splice(0); for (const cb of cbs) cb(performance.now()); return cbs.length; },
  resize(w, h) { canvas.width = w; canvas.height = h; size = [w, h]; makeTargets(w, h); window.dispatchEvent(new Event('resize')); },
  pixels() { const px = new Uint8Array(canvas.width * canvas.height * 4);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null); gl.readPixels(0, 0, canvas.width, canvas.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return { width: canvas.width, height: canvas.height, data: Array.from(px) }; },
  error: () => gl.getError(),
};
// The effects the page made: the recorder the page's import map puts in front of the bundle fills it.
window.lutaoDebug = { instances: [] };
Object.assign(window, { gl, canvas, camera, drawScene });
