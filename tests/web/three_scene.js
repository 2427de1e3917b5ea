// A user's own three.js scene for the README-as-test (tests/test_bundle_readmes.py): not a lutao
// scene. A torus knot above a ground plane, two boxes, two walls meeting in a corner; lit materials.
// It defines, as a user's page would, the globals the README's code uses: renderer, scene, camera.
import * as THREE from 'three';
import { EffectComposer } from 'three/addons/postprocessing/EffectComposer.js';

// The depth conventions a user's scene may have: ?reversed=1 (reversedDepthBuffer), ?log=1
// (logarithmicDepthBuffer), ?far=1e4, ?ortho=1 (an OrthographicCamera).
const q = new URLSearchParams(location.search);
const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true,
  reversedDepthBuffer: q.get('reversed') === '1', logarithmicDepthBuffer: q.get('log') === '1' });
renderer.setPixelRatio(1);
renderer.setSize(window.innerWidth, window.innerHeight);
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x4d73b3);
const FAR = Number(q.get('far') || 20);
const camera = q.get('ortho') === '1' ? new THREE.OrthographicCamera(-3, 3, 2, -2, 0.1, FAR)
  : new THREE.PerspectiveCamera(50, window.innerWidth / window.innerHeight, 0.1, FAR);
camera.position.set(2.6, 1.7, 3.2);
camera.lookAt(0, 0.5, 0);
const mat = new THREE.MeshStandardMaterial({ color: 0xd9ccb3, roughness: 0.9 });
const ground = new THREE.Mesh(new THREE.PlaneGeometry(8, 8), mat);
ground.rotation.x = -Math.PI / 2;
const wall = new THREE.Mesh(new THREE.PlaneGeometry(8, 1.6), mat);
wall.position.set(0, 0.8, -1.5);
const wall2 = new THREE.Mesh(new THREE.PlaneGeometry(8, 1.6), mat);
wall2.rotation.y = Math.PI / 2;
wall2.position.set(-2.5, 0.8, 0);
const box = new THREE.Mesh(new THREE.BoxGeometry(0.9, 0.9, 0.9), mat);
box.position.set(-0.9, 0.45, -1.05);
const box2 = new THREE.Mesh(new THREE.BoxGeometry(0.5, 0.5, 0.5), mat);
box2.position.set(1.5, 0.25, 1.0);
const knot = new THREE.Mesh(new THREE.TorusKnotGeometry(0.35, 0.12, 160, 24), mat);
knot.position.set(0.3, 0.75, 0.5);
scene.add(ground, wall, wall2, box, box2, knot);
scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 1.5));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(2, 4, 3);
scene.add(sun);

const pending = [];
window.requestAnimationFrame = (cb) => { pending.push(cb); return pending.length; };
const gl = renderer.getContext();
window.lutaoTest = {
  camera: { near: camera.near, far: camera.far, fovY: camera.fov, eye: camera.position.toArray(), at: [0, 0.5, 0],
            ...(camera.isOrthographicCamera ? { orthographic: true, left: -3, right: 3, top: 2, bottom: -2 } : {}) },
  pending: () => pending.length,
  step() { const cbs = pending.splice(0); for (const cb of cbs) cb(performance.now()); return cbs.length; },
  pixels() { const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight, px = new Uint8Array(w * h * 4);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null); gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return { width: w, height: h, data: Array.from(px) }; },
  error: () => gl.getError(),
};
// The scene's renders since the last ask (renderer.render with the user's scene): the AO's own
// full-screen passes render scenes of their own and are not counted.
let sceneRenders = 0;
const render = renderer.render.bind(renderer);
renderer.render = (s, c) => { if (s === scene) sceneRenders++; return render(s, c); };
window.lutaoTest.sceneRenders = () => { const n = sceneRenders; sceneRenders = 0; return n; };
// The AO passes the page made, for the test to read (the bundle keeps no global of its own): each
// LutaoAOPass as it is added to a composer (three's public addPass; the same module the README imports).
const instances = [];
const addPass = EffectComposer.prototype.addPass;
EffectComposer.prototype.addPass = function (pass) {
  if (pass.constructor?.name === 'LutaoAOPass') instances.push(pass);
  return addPass.call(this, pass);
};
window.lutaoDebug = { instances };
Object.assign(window, { renderer, scene, camera });
