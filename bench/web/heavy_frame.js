// The whole frame (the scene + its AO) on a heavy scene, in three.js and Babylon.js, for
// bench/heavy_frame.py: one generator builds the same geometry in both engines (a 128x128-segment
// ground and instanced spheres: tens of thousands of triangles), each entry is the scene alone, lutao
// on the engine's own depth, lutao rendering its own depth, or a peer (N8AO, GTAOPass, SSAO2) as its
// users set it up; every entry has a WebGL context of its own, and the entries are timed in
// interleaved rounds by two clocks: the wall clock around the frames and a 1-pixel read-back that
// waits for them, and EXT_disjoint_timer_query_webgl2 where the browser has it (SwiftShader has not).
import * as THREE from 'three';
import { EffectComposer } from 'three/addons/postprocessing/EffectComposer.js';
import { RenderPass } from 'three/addons/postprocessing/RenderPass.js';
import { GTAOPass } from 'three/addons/postprocessing/GTAOPass.js';
import { N8AOPass } from 'n8ao';

const B = window.BABYLON;

// ---- the scene, as arrays both engines take ----------------------------------------------------------

function grid(n, size) {
  const pos = [], nor = [], idx = [];
  for (let j = 0; j <= n; j++) {
    for (let i = 0; i <= n; i++) {
      const x = (i / n - 0.5) * size, z = (j / n - 0.5) * size;
      pos.push(x, 0.15 * Math.sin(x * 1.3) * Math.cos(z * 1.1), z);
      nor.push(0, 1, 0);
    }
  }
  for (let j = 0; j < n; j++) {
    for (let i = 0; i < n; i++) {
      const a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      idx.push(a, c, b, b, c, d);
    }
  }
  // Normals of the displaced grid, from the neighbours.
  for (let j = 0; j <= n; j++) {
    for (let i = 0; i <= n; i++) {
      const k = j * (n + 1) + i, l = j * (n + 1) + Math.max(0, i - 1), r = j * (n + 1) + Math.min(n, i + 1);
      const u = Math.max(0, j - 1) * (n + 1) + i, dn = Math.min(n, j + 1) * (n + 1) + i;
      const dx = [pos[3 * r] - pos[3 * l], pos[3 * r + 1] - pos[3 * l + 1], pos[3 * r + 2] - pos[3 * l + 2]];
      const dz = [pos[3 * dn] - pos[3 * u], pos[3 * dn + 1] - pos[3 * u + 1], pos[3 * dn + 2] - pos[3 * u + 2]];
      const c = [dz[1] * dx[2] - dz[2] * dx[1], dz[2] * dx[0] - dz[0] * dx[2], dz[0] * dx[1] - dz[1] * dx[0]];
      const m = Math.hypot(...c) || 1;
      nor[3 * k] = c[0] / m; nor[3 * k + 1] = c[1] / m; nor[3 * k + 2] = c[2] / m;
    }
  }
  return { pos, nor, idx };
}

function sphere(rings, segs, r) {
  const pos = [], nor = [], idx = [];
  for (let j = 0; j <= rings; j++) {
    const t = (j / rings) * Math.PI;
    for (let i = 0; i <= segs; i++) {
      const p = (i / segs) * 2 * Math.PI;
      const n = [Math.sin(t) * Math.cos(p), Math.cos(t), Math.sin(t) * Math.sin(p)];
      pos.push(n[0] * r, n[1] * r, n[2] * r);
      nor.push(...n);
    }
  }
  for (let j = 0; j < rings; j++) {
    for (let i = 0; i < segs; i++) {
      const a = j * (segs + 1) + i, b = a + 1, c = a + segs + 1, d = c + 1;
      idx.push(a, b, c, b, d, c);
    }
  }
  return { pos, nor, idx };
}

export function heavySpec(spec) {
  const g = grid(spec.grid, 12);
  const s = sphere(spec.rings, spec.segments, 0.22);
  const at = [];
  let seed = 7;
  const rnd = () => ((seed = (seed * 16807) % 2147483647) / 2147483647);
  for (let k = 0; k < spec.instances; k++) at.push([(rnd() - 0.5) * 10, 0.12 + rnd() * 0.2, (rnd() - 0.5) * 10]);
  const triangles = g.idx.length / 3 + (s.idx.length / 3) * spec.instances;
  return { ground: g, ball: s, at, triangles };
}

// ---- three.js -----------------------------------------------------------------------------------------

function threeGeometry(m) {
  const geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.Float32BufferAttribute(m.pos, 3));
  geo.setAttribute('normal', new THREE.Float32BufferAttribute(m.nor, 3));
  geo.setIndex(m.idx);
  return geo;
}

function threeScene(h, spec) {
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0.3, 0.45, 0.7);
  const mat = new THREE.MeshStandardMaterial({ color: 0xd9ccb3, roughness: 0.9 });
  scene.add(new THREE.Mesh(threeGeometry(h.ground), mat));
  const balls = new THREE.InstancedMesh(threeGeometry(h.ball), mat, h.at.length);
  const m = new THREE.Matrix4();
  h.at.forEach((p, i) => balls.setMatrixAt(i, m.makeTranslation(p[0], p[1], p[2])));
  scene.add(balls);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 1.5));
  const sun = new THREE.DirectionalLight(0xffffff, 1.5);
  sun.position.set(2, 4, 3);
  scene.add(sun);
  const camera = new THREE.PerspectiveCamera(50, spec.width / spec.height, 0.1, 50);
  camera.position.set(0, 2.2, 5.5);
  camera.lookAt(0, 0, 0);
  return { scene, camera };
}

async function threeEntry(h, spec, entry) {
  const { width: w, height: hh } = spec;
  const renderer = new THREE.WebGLRenderer({ antialias: false });
  renderer.setPixelRatio(1);
  renderer.setSize(w, hh, false);
  const { scene, camera } = threeScene(h, spec);
  // The composer's target as the bundle README writes it (a float DepthTexture) where lutao reads it.
  const withDepth = entry.kind === 'scene' || entry.kind === 'lutao';
  const rt = withDepth ? new THREE.WebGLRenderTarget(w, hh, { type: THREE.HalfFloatType,
    depthTexture: new THREE.DepthTexture(w, hh, THREE.FloatType) }) : undefined;
  const composer = new EffectComposer(renderer, rt);
  composer.setSize(w, hh);
  let pass = null;
  if (entry.kind !== 'n8ao') composer.addPass(new RenderPass(scene, camera));
  if (entry.kind === 'gtao') pass = new GTAOPass(scene, camera, w, hh);
  else if (entry.kind === 'n8ao') pass = new N8AOPass(scene, camera, w, hh);
  else if (entry.kind === 'lutao' || entry.kind === 'lutao-own') {
    const { LutaoAOPass } = await import(entry.base + 'lutao-three.js');
    const { loadBundle } = await import(entry.base + 'lutao-bundle.js');
    pass = new LutaoAOPass(scene, camera, w, hh, { depthSource: entry.kind === 'lutao' ? 'composer' : 'own',
                                                  bundle: await loadBundle(new URL(entry.base, location.href)) });
    await pass.ready;
  }
  if (pass) composer.addPass(pass);
  const gl = renderer.getContext();
  return {
    gl,
    frame() { composer.render(); },
    dispose() { composer.dispose(); pass?.dispose?.(); renderer.dispose(); renderer.forceContextLoss(); },
  };
}

// ---- Babylon.js ---------------------------------------------------------------------------------------

function babylonMesh(name, m, scene) {
  const mesh = new B.Mesh(name, scene);
  const vd = new B.VertexData();
  vd.positions = m.pos;
  vd.normals = m.nor;
  vd.indices = m.idx;
  vd.applyToMesh(mesh);
  return mesh;
}

async function babylonEntry(h, spec, entry) {
  const { width: w, height: hh } = spec;
  const canvas = document.createElement('canvas');
  canvas.width = w; canvas.height = hh;
  document.body.appendChild(canvas);
  const engine = new B.Engine(canvas, false, { preserveDrawingBuffer: true, antialias: false, stencil: true });
  engine.setSize(w, hh);
  const scene = new B.Scene(engine);
  scene.useRightHandedSystem = true;
  scene.clearColor = new B.Color4(0.3, 0.45, 0.7, 1);
  const mat = new B.StandardMaterial('m', scene);
  mat.diffuseColor = new B.Color3(0.85, 0.8, 0.7);
  babylonMesh('ground', h.ground, scene).material = mat;
  const ball = babylonMesh('ball', h.ball, scene);
  ball.material = mat;
  const buf = new Float32Array(16 * h.at.length);
  h.at.forEach((p, i) => B.Matrix.Translation(p[0], p[1], p[2]).copyToArray(buf, 16 * i));
  ball.thinInstanceSetBuffer('matrix', buf, 16);
  new B.HemisphericLight('sky', new B.Vector3(0.3, 1, 0.2), scene);
  const camera = new B.FreeCamera('cam', new B.Vector3(0, 2.2, 5.5), scene);
  camera.setTarget(B.Vector3.Zero());
  camera.fov = (50 * Math.PI) / 180;
  camera.minZ = 0.1; camera.maxZ = 50;
  let pipeline = null;
  if (entry.kind === 'ssao2') {
    pipeline = new B.SSAO2RenderingPipeline('ssao2', scene, { ssaoRatio: 1, blurRatio: 1 }, [camera]);
  } else if (entry.kind === 'lutao' || entry.kind === 'lutao-own') {
    // The bundle's script-tag entry, made on this page's BABYLON (lutao-babylon.js imports @babylonjs/core).
    const { LutaoAORenderingPipeline } = (await import(entry.base + 'lutao-babylon-umd.js')).lutaoBabylon(B);
    const { loadBundle } = await import(entry.base + 'lutao-bundle.js');
    pipeline = new LutaoAORenderingPipeline('lutao', scene, camera, { depthSource: entry.kind === 'lutao' ? 'prepass' : 'own',
                                                                        bundle: await loadBundle(new URL(entry.base, location.href)) });
    await pipeline.ready;
  }
  await scene.whenReadyAsync();
  const gl = canvas.getContext('webgl2');
  return {
    gl,
    frame() { scene.render(); },
    dispose() { pipeline?.dispose(); scene.dispose(); engine.dispose(); canvas.remove(); },
  };
}

// ---- timing -------------------------------------------------------------------------------------------

function finish(gl) {
  const px = new Uint8Array(4);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
}

// The GPU's own clock around the frames, where the context has the extension.
function gpuTimer(gl) {
  const ext = gl.getExtension('EXT_disjoint_timer_query_webgl2');
  if (!ext) return null;
  return {
    begin() { const q = gl.createQuery(); gl.beginQuery(ext.TIME_ELAPSED_EXT, q); return q; },
    end() { gl.endQuery(ext.TIME_ELAPSED_EXT); },
    async result(q) {
      for (let k = 0; k < 2000; k++) {
        if (gl.getQueryParameter(q, gl.QUERY_RESULT_AVAILABLE)) {
          const ns = gl.getParameter(ext.GPU_DISJOINT_EXT) ? null : gl.getQueryParameter(q, gl.QUERY_RESULT);
          gl.deleteQuery(q);
          return ns === null ? null : ns / 1e6;
        }
        await new Promise((r) => setTimeout(r, 1));
      }
      return null;
    },
  };
}

const ENTRY = { three: threeEntry, babylon: babylonEntry };

window.lutaoHeavyTime = async ({ spec, engine, entries, rounds, frames }) => {
  const h = heavySpec(spec);
  const made = [];
  for (const en of entries) {
    const e = await ENTRY[engine](h, spec, en);
    e.frame(); e.frame(); finish(e.gl);          // every program compiled, every target made
    made.push([en.name, e, gpuTimer(e.gl)]);
  }
  const wall = Object.fromEntries(entries.map((en) => [en.name, []]));
  const gpu = Object.fromEntries(entries.map((en) => [en.name, []]));
  for (let r = 0; r < rounds; r++) {
    const order = made.map((_, i) => made[(i + r) % made.length]);
    for (const [name, e, timer] of order) {
      const q = timer?.begin();
      const t0 = performance.now();
      for (let k = 0; k < frames; k++) e.frame();
      if (timer) timer.end();
      finish(e.gl);
      wall[name].push((performance.now() - t0) / frames);
      if (timer) {
        const ms = await timer.result(q);
        if (ms !== null) gpu[name].push(ms / frames);
      }
    }
  }
  for (const [, e] of made) e.dispose();
  return { wall, gpu, triangles: h.triangles };
};
window.lutaoHeavyReady = true;
