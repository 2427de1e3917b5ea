// A user's own Babylon.js scene for the README-as-test (tests/test_bundle_readmes.py): not a lutao
// scene. A sphere resting on a ground, a box against it, a wall behind; lit standard materials. It
// defines, as a user's page would, the globals the README's code uses: engine, scene, camera, canvas.
// Babylon comes from the @babylonjs/core ES modules (the README's import map), as Babylon's users
// import it: the same module instances the bundle imports.
import { Camera } from '@babylonjs/core/Cameras/camera.js';
import { FreeCamera } from '@babylonjs/core/Cameras/freeCamera.js';
import { Engine } from '@babylonjs/core/Engines/engine.js';
import { HemisphericLight } from '@babylonjs/core/Lights/hemisphericLight.js';
import { StandardMaterial } from '@babylonjs/core/Materials/standardMaterial.js';
import { Color3, Color4 } from '@babylonjs/core/Maths/math.color.js';
import { Vector3 } from '@babylonjs/core/Maths/math.vector.js';
import { Mesh } from '@babylonjs/core/Meshes/mesh.js';
import { MeshBuilder } from '@babylonjs/core/Meshes/meshBuilder.js';
import { PostProcessRenderPipelineManager } from '@babylonjs/core/PostProcesses/RenderPipeline/postProcessRenderPipelineManager.js';
import { Scene } from '@babylonjs/core/scene.js';

const canvas = document.createElement('canvas');
canvas.width = window.innerWidth; canvas.height = window.innerHeight;
canvas.style.cssText = 'display: block; width: 100vw; height: 100vh';
document.body.appendChild(canvas);
const engine = new Engine(canvas, false, { preserveDrawingBuffer: true, stencil: false, antialias: false });
// The depth conventions a user's scene may have: ?reversed=1 (engine.useReverseDepthBuffer), ?far=1e4
// (maxZ), ?infinite=1 (maxZ = 0, Babylon's infinite far plane), ?ortho=1 (an orthographic camera).
const q = new URLSearchParams(location.search);
if (q.get('reversed') === '1') engine.useReverseDepthBuffer = true;
const scene = new Scene(engine);
scene.useRightHandedSystem = true;     // as three and WebGL: the test reads world positions back
scene.clearColor = new Color4(0.3, 0.45, 0.7, 1);
const camera = new FreeCamera('cam', new Vector3(2.6, 1.7, 3.2), scene);
camera.setTarget(new Vector3(0, 0.5, 0));
camera.fov = 50 * Math.PI / 180;
camera.minZ = 0.1; camera.maxZ = q.get('infinite') === '1' ? 0 : Number(q.get('far') || 20);
if (q.get('ortho') === '1') {
  camera.mode = Camera.ORTHOGRAPHIC_CAMERA;
  Object.assign(camera, { orthoLeft: -3, orthoRight: 3, orthoTop: 2, orthoBottom: -2 });
}
new HemisphericLight('sky', new Vector3(0.3, 1, 0.2), scene);
const mat = new StandardMaterial('m', scene);
mat.diffuseColor = new Color3(0.85, 0.8, 0.7);
const ground = MeshBuilder.CreateGround('ground', { width: 8, height: 8 }, scene);
const wall = MeshBuilder.CreatePlane('wall', { width: 8, height: 1.6, sideOrientation: Mesh.DOUBLESIDE }, scene);
wall.position.set(0, 0.8, -1.5);
const box = MeshBuilder.CreateBox('box', { size: 0.9 }, scene);
box.position.set(-0.9, 0.45, -1.05);
const ball = MeshBuilder.CreateSphere('ball', { diameter: 1.0, segments: 32 }, scene);
ball.position.set(0.7, 0.5, 0.2);
for (const m of [ground, wall, box, ball]) m.material = mat;

const pending = [];
window.requestAnimationFrame = (cb) => { pending.push(cb); return pending.length; };
const gl = canvas.getContext('webgl2');     // the engine's own context
window.lutaoTest = {
  // far: the G-buffer's depth unit (the AO's far: 10^4 x near with an infinite far plane).
  camera: { near: camera.minZ, far: camera.maxZ || camera.minZ * 1e4, fovY: 50, eye: [2.6, 1.7, 3.2], at: [0, 0.5, 0],
            ...(q.get('ortho') === '1' ? { orthographic: true, left: -3, right: 3, top: 2, bottom: -2 } : {}) },
  pending: () => pending.length,
  step() { const cbs = pending.splice(0); for (const cb of cbs) cb(performance.now()); return cbs.length; },
  pixels() { const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight, px = new Uint8Array(w * h * 4);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null); gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return { width: w, height: h, data: Array.from(px) }; },
  error: () => gl.getError(),
};
// The scene's renders since the last ask: the draws of the ball (its index count is the scene's
// alone; every full-screen pass draws 6 indices), whatever render Babylon draws it in.
let sceneRenders = 0;
const ballIndices = ball.getTotalIndices();
const drawElements = gl.drawElements.bind(gl);
gl.drawElements = (mode, count, type, offset) => { if (count === ballIndices) sceneRenders++; return drawElements(mode, count, type, offset); };
window.lutaoTest.sceneRenders = () => { const n = sceneRenders; sceneRenders = 0; return n; };
// The pipelines the page made, for the test to read (the bundle keeps no global of its own): each
// one as it is added to a pipeline manager (Babylon's public addPipeline; the class alone imported:
// the scene component that makes the manager is the bundle's to import).
const instances = [];
const addPipeline = PostProcessRenderPipelineManager.prototype.addPipeline;
PostProcessRenderPipelineManager.prototype.addPipeline = function (p) {
  if (p.constructor?.name === 'LutaoAORenderingPipeline') instances.push(p);      // not the page's other pipelines
  return addPipeline.call(this, p);
};
window.lutaoDebug = { instances };
Object.assign(window, { engine, scene, camera, canvas });
