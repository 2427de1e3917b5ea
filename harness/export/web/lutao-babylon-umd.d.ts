// lutao-babylon-umd.js: lutao's AO on the babylonjs script-tag build: lutaoBabylon(BABYLON) gives the
// classes lutao-babylon.js exports, made on that namespace (never read from a global).
/// <reference types="babylonjs" />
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
interface LutaoAORenderingPipeline extends Parameters {}
/** The class lutaoBabylon(BABYLON) makes (not a top-level export: it extends that namespace's class). */
declare class LutaoAORenderingPipeline extends BABYLON.PostProcessRenderPipeline {
  constructor(name: string, scene: BABYLON.Scene, cameras: BABYLON.Camera | BABYLON.Camera[], options?: LutaoAOPipelineOptions);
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
  readonly depthRenderer: BABYLON.DepthRenderer | null;
  setParameters(values: Partial<Parameters>): void;
  read(name: 'gbuffer' | 'ao' | 'ao_full' | 'ao_blurred'): Promise<ReadImage>;
  dispose(): void;
}

export type { LutaoAORenderingPipeline };

export interface ProgramState {
  upload(name: string, image: Pick<Image, 'width' | 'height' | 'data'>, format?: string | null, sampler?: object | null): BABYLON.RawTexture;
  setTexture(name: string, texture: BABYLON.ThinTexture): void;
  setUniforms(values: Record<string, UniformValue>): void;
  setCamera(camera: { near: number; far: number; fovY: number; radius: number; width: number; height: number }): void;
  apply(effect: BABYLON.Effect): void;
}
export function createPostProcess(babylon: typeof BABYLON, camera: BABYLON.Camera, p: BundleProgram, inputs?: object,
                                  options?: { ratio?: number }): ProgramState & { postProcess: BABYLON.PostProcess };
export function createEffect(babylon: typeof BABYLON, engine: BABYLON.AbstractEngine, p: BundleProgram, inputs?: object):
  ProgramState & { wrapper: BABYLON.EffectWrapper; render(target?: BABYLON.RenderTargetWrapper | null): Promise<void>; dispose(): void };
export function rawTexture(babylon: typeof BABYLON, sceneOrEngine: BABYLON.Scene | BABYLON.AbstractEngine, slot: object,
                           image: Pick<Image, 'width' | 'height' | 'data'>, format?: string | null, sampler?: object | null): BABYLON.RawTexture;
/** The pipeline and the one-program helpers made on `babylon` (the babylonjs build's BABYLON). */
export function lutaoBabylon(babylon: typeof BABYLON): {
  LutaoAORenderingPipeline: typeof LutaoAORenderingPipeline;
  OUTPUT: typeof LutaoAORenderingPipeline.OUTPUT;
  DEPTH_SOURCES: typeof DEPTH_SOURCES;
  createPostProcess(camera: BABYLON.Camera, p: BundleProgram, inputs?: object, options?: { ratio?: number }):
    ProgramState & { postProcess: BABYLON.PostProcess };
  createEffect(engine: BABYLON.AbstractEngine, p: BundleProgram, inputs?: object):
    ProgramState & { wrapper: BABYLON.EffectWrapper; render(target?: BABYLON.RenderTargetWrapper | null): Promise<void>; dispose(): void };
  rawTexture(sceneOrEngine: BABYLON.Scene | BABYLON.AbstractEngine, slot: object, image: Pick<Image, 'width' | 'height' | 'data'>,
             format?: string | null, sampler?: object | null): BABYLON.RawTexture;
};
