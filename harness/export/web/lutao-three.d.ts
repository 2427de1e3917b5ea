// lutao-three.js: lutao's AO as a three.js EffectComposer pass.
import type * as THREE from 'three';
import { Pass } from 'three/addons/postprocessing/Pass.js';
import type { Bundle, BundleProgram, Image, ProgramContract } from './lutao-bundle.js';
import type { Parameters } from './lutao-effect.js';
import type { UniformValue } from './lutao-uniforms.js';

export { uniformsFromCamera } from './lutao-uniforms.js';
export { OUTPUT } from './lutao-effect.js';

export type DepthSource = 'auto' | 'composer' | 'own';
/** Where the pass takes the scene's depth from: 'auto' (setGBuffer's, else the composer's read buffer's
 *  depthTexture, else its own render), 'composer' (refused without one), 'own' (a second scene render). */
export const DEPTH_SOURCES: readonly DepthSource[];
export interface LutaoAOPassOptions extends Partial<Parameters> {
  depthSource?: DepthSource;
  /** The app's own depth (and view normals packed n * 0.5 + 0.5): as setGBuffer. */
  depthTexture?: THREE.DepthTexture | null;
  normalTexture?: THREE.Texture | null;
  /** Own render only. true: render view normals for the G-buffer; false: rebuild them from depth. */
  normals?: boolean;
  bundle?: Bundle | null;
  program?: string | null;
}
export interface ReadImage { width: number; height: number; data: Float32Array }
// The parameters as checked properties (pass.radius = 3): the class's own, merged from Parameters.
export interface LutaoAOPass extends Parameters {}
export class LutaoAOPass extends Pass {
  constructor(scene: THREE.Scene, camera: THREE.PerspectiveCamera, width: number, height: number, options?: LutaoAOPassOptions);
  /** Resolves once the bundle is loaded and every program compiled: await it before the first frame. */
  readonly ready: Promise<LutaoAOPass>;
  readonly size: { width: number; height: number };
  readonly parameters: Parameters;
  /** The output modes by name (GTAOPass.OUTPUT's idiom): pass.output = LutaoAOPass.OUTPUT.AO. */
  static readonly OUTPUT: { readonly AO: 'ao'; readonly COMPOSITED: 'composited'; readonly SPLIT: 'split' };
  /** The G-buffer's storage: always 'float' here (full depth precision). */
  readonly gbufferFormat: 'float';
  scene: THREE.Scene;
  camera: THREE.PerspectiveCamera;
  depthSource: DepthSource;
  /** Which depth the last frame used. */
  readonly depthUsed: 'given' | 'composer' | 'own' | null;
  /** The app's own G-buffer, as GTAOPass.setGBuffer: a DepthTexture and optionally view normals; null: depthSource. */
  setGBuffer(depthTexture: THREE.DepthTexture | null, normalTexture?: THREE.Texture | null): void;
  setParameters(values: Partial<Parameters>): void;
  setSize(width: number, height: number): void;
  render(renderer: THREE.WebGLRenderer, writeBuffer: THREE.WebGLRenderTarget, readBuffer: THREE.WebGLRenderTarget): void;
  read(name: 'gbuffer' | 'ao' | 'ao_full' | 'ao_blurred', renderer?: THREE.WebGLRenderer): ReadImage;
  dispose(): void;
}

/** One lutao program drawn full screen (the low-level path). */
export class ProgramPass extends Pass {
  constructor(p: BundleProgram);
  contract: ProgramContract;
  material: THREE.RawShaderMaterial;
  upload(name: string, image: Pick<Image, 'width' | 'height' | 'data'>, format?: string | null, sampler?: Record<string, unknown> | null): THREE.DataTexture;
  setTexture(name: string, texture: THREE.Texture): void;
  setUniforms(values: Record<string, UniformValue>): void;
  setCamera(camera: { near: number; far: number; fovY: number; radius: number; width: number; height: number }): void;
  dispose(): void;
}
export class LutaoProgramPass extends ProgramPass {
  constructor(p: BundleProgram, inputs?: Partial<Bundle>);
  setGBuffer(texture: THREE.Texture): void;
}
export class LutaoGBufferPass extends ProgramPass {
  constructor(p: BundleProgram, width?: number, height?: number);
  target: THREE.WebGLRenderTarget;
  setDepth(depthTexture: THREE.DepthTexture, camera: object, normalTexture?: THREE.Texture | null): void;
  setSize(width: number, height: number): void;
}
export function renderProgram(renderer: THREE.WebGLRenderer, pass: ProgramPass, target?: THREE.WebGLRenderTarget | null): void;
export function dataTexture(slot: object, image: Pick<Image, 'width' | 'height' | 'data'>, format?: string | null, sampler?: object | null): THREE.DataTexture;
export function applySampler<T extends THREE.Texture>(t: T, s: object): T;
export function createMaterial(program: ProgramContract, sources: { vertex: string; fragment: string }): THREE.RawShaderMaterial;
