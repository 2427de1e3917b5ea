// lutao-webgl.js: lutao's AO in WebGL 1 / WebGL 2.
import type { Bundle, Image, ProgramContract } from './lutao-bundle.js';
import type { Camera, DepthConventions, Parameters } from './lutao-effect.js';
import type { UniformValue } from './lutao-uniforms.js';

export { uniformsFromCamera } from './lutao-uniforms.js';
export { OUTPUT } from './lutao-effect.js';

type GL = WebGLRenderingContext | WebGL2RenderingContext;

export interface LutaoAOOptions extends Partial<Parameters>, DepthConventions {
  width: number;
  height: number;
  /** A loadBundle() result; default: the bundle this module is in. */
  bundle?: Bundle | null;
  /** shader[.variant]; default: the bundle's own. */
  program?: string | null;
}
export interface ReadImage {
  width: number;
  height: number;
  /** RGBA floats in 0..1, row 0 = bottom. */
  data: Float32Array;
}
/** The parameters are also properties (ao.radius = 3, checked); the object is sealed. */
export interface LutaoAO extends Parameters {
  readonly parameters: Parameters;
  readonly size: { width: number; height: number };
  /** The depth conventions it was made for (a camera's own replace them per frame). */
  readonly conventions: Required<DepthConventions>;
  /** The G-buffer's storage: 'float' (full precision) or 'byte' (RGBA8: depth steps of far/65536). */
  readonly gbufferFormat: 'float' | 'byte';
  setParameters(values: Partial<Parameters>): void;
  resize(width: number, height: number): void;
  /** Saves and restores every piece of GL state it touches. */
  render(depth: WebGLTexture, camera: Camera, options?: { color?: WebGLTexture | null; normal?: WebGLTexture | null; target?: WebGLFramebuffer | null }): void;
  read(name: 'gbuffer' | 'ao' | 'ao_full' | 'ao_blurred'): ReadImage;
  dispose(): void;
}
export function createLutaoAO(gl: GL, options: LutaoAOOptions): Promise<LutaoAO>;

export interface Pass {
  program: WebGLProgram;
  contract: ProgramContract;
  upload(name: string, image: Pick<Image, 'width' | 'height' | 'data'>, format?: string | null, sampler?: Record<string, unknown> | null): WebGLTexture;
  bind(name: string, texture: WebGLTexture, sampler?: Record<string, unknown> | null): void;
  setUniforms(values: Record<string, UniformValue>): void;
  draw(target: { framebuffer?: WebGLFramebuffer | null; width: number; height: number }): void;
  dispose(): void;
}
export function createPass(gl: GL, program: ProgramContract, sources: { vertex: string; fragment: string }): Pass;
/** WebGL 1: enables (gl.getExtension) every extension the program's stages need -- each stage's
 *  `extensions` in the contract, else its source's `#extension` directives -- and returns their
 *  WebGL names; throws naming one the context lacks. createPass calls it; WebGL 2: []. */
export function enableExtensions(gl: GL, program: ProgramContract, sources: { vertex: string; fragment: string }): string[];
export type GLState = Record<string, unknown>;
export function saveState(gl: GL, units: number[]): GLState;
export function restoreState(gl: GL, state: GLState): void;
