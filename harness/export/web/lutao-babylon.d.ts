// lutao-babylon.js: lutao's AO as a Babylon.js post-process render pipeline, on the @babylonjs/core
// ES modules (lutao-babylon-umd.d.ts: the babylonjs script-tag build).
import type { Camera } from '@babylonjs/core/Cameras/camera.js';
import type { AbstractEngine } from '@babylonjs/core/Engines/abstractEngine.js';
import type { RenderTargetWrapper } from '@babylonjs/core/Engines/renderTargetWrapper.js';
import type { Effect } from '@babylonjs/core/Materials/effect.js';
import type { EffectWrapper } from '@babylonjs/core/Materials/effectRenderer.js';
import type { RawTexture } from '@babylonjs/core/Materials/Textures/rawTexture.js';
import type { ThinTexture } from '@babylonjs/core/Materials/Textures/thinTexture.js';
import type { PostProcess } from '@babylonjs/core/PostProcesses/postProcess.js';
import type { PostProcessRenderPipeline } from '@babylonjs/core/PostProcesses/RenderPipeline/postProcessRenderPipeline.js';
import type { DepthRenderer } from '@babylonjs/core/Rendering/depthRenderer.js';
import type { Scene } from '@babylonjs/core/scene.js';
import type { Bundle, BundleProgram, Image } from './lutao-bundle.js';
import type { Parameters } from './lutao-effect.js';
import type { UniformValue } from './lutao-uniforms.js';

export { uniformsFromCamera } from './lutao-uniforms.js';
export { OUTPUT } from './lutao-effect.js';

export type DepthSource = 'auto' | 'prepass' | 'own';
/** Where the pipeline takes the scene's depth from: 'auto' (the PrePassRenderer where the engine has
 *  one, else its own depth render), 'prepass' (refused without one), 'own' (a second scene render). */
export const DEPTH_SOURCES: readonly DepthSource[];
export interface LutaoAOPipelineOptions extends Partial<Parameters> {
  depthSource?: DepthSource;
  bundle?: Bundle | null;
  program?: string | null;
}
export interface ReadImage { width: number; height: number; data: Float32Array }
// The parameters as checked properties (pass.radius = 3): the class's own, merged from Parameters.
export interface LutaoAORenderingPipeline extends Parameters {}
export class LutaoAORenderingPipeline extends PostProcessRenderPipeline {
  constructor(name: string, scene: Scene, cameras: Camera | Camera[], options?: LutaoAOPipelineOptions);
  /** Resolves once the bundle is loaded, every effect compiled and the pipeline attached. */
  readonly ready: Promise<LutaoAORenderingPipeline>;
  readonly size: { width: number; height: number };
  readonly parameters: Parameters;
  /** The output modes by name (GTAOPass.OUTPUT's idiom): pass.output = LutaoAOPass.OUTPUT.AO. */
  static readonly OUTPUT: { readonly AO: 'ao'; readonly COMPOSITED: 'composited'; readonly SPLIT: 'split' };
  /** The G-buffer's storage: always 'float' here (full depth precision). */
  readonly gbufferFormat: 'float';
  /** Which depth the frames use, once ready. */
  readonly depthUsed: 'prepass' | 'own' | null;
  /** The scene's depth renderer, when it draws the depth itself ('own'). */
  readonly depthRenderer: DepthRenderer | null;
  setParameters(values: Partial<Parameters>): void;
  read(name: 'gbuffer' | 'ao' | 'ao_full' | 'ao_blurred'): Promise<ReadImage>;
  dispose(): void;
}

export interface ProgramState {
  upload(name: string, image: Pick<Image, 'width' | 'height' | 'data'>, format?: string | null, sampler?: object | null): RawTexture;
  setTexture(name: string, texture: ThinTexture): void;
  setUniforms(values: Record<string, UniformValue>): void;
  setCamera(camera: { near: number; far: number; fovY: number; radius: number; width: number; height: number }): void;
  apply(effect: Effect): void;
}
export function createPostProcess(camera: Camera, p: BundleProgram, inputs?: object,
                                  options?: { ratio?: number }): ProgramState & { postProcess: PostProcess };
export function createEffect(engine: AbstractEngine, p: BundleProgram, inputs?: object):
  ProgramState & { wrapper: EffectWrapper; render(target?: RenderTargetWrapper | null): Promise<void>; dispose(): void };
export function rawTexture(sceneOrEngine: Scene | AbstractEngine, slot: object,
                           image: Pick<Image, 'width' | 'height' | 'data'>, format?: string | null, sampler?: object | null): RawTexture;
