// lutao-webgpu.js: lutao's AO in WebGPU.
import type { Bundle, Image, ProgramContract } from './lutao-bundle.js';
import type { Camera, DepthConventions, Parameters } from './lutao-effect.js';
import type { UniformValue } from './lutao-uniforms.js';

export { uniformsFromCamera } from './lutao-uniforms.js';
export { OUTPUT } from './lutao-effect.js';

type TextureLike = GPUTexture | GPUTextureView;

export interface LutaoAOOptions extends Partial<Parameters>, DepthConventions {
  width: number;
  height: number;
  /** The target's format (the canvas's navigator.gpu.getPreferredCanvasFormat()); default rgba8unorm. */
  format?: GPUTextureFormat;
  bundle?: Bundle | null;
  program?: string | null;
}
export interface ReadImage {
  width: number;
  height: number;
  /** RGBA floats in 0..1, row 0 = bottom (lutao's order). */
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
  /** Textures and the frame in WebGPU's own row order (top row first). */
  render(depth: TextureLike, camera: Camera, options: { target: TextureLike; color?: TextureLike | null; normal?: TextureLike | null; encoder?: GPUCommandEncoder | null }): void;
  read(name: 'gbuffer' | 'ao' | 'ao_full' | 'ao_blurred'): Promise<ReadImage>;
  dispose(): void;
}
export function createLutaoAO(device: GPUDevice, options: LutaoAOOptions): Promise<LutaoAO>;

export interface Pass {
  pipeline: GPURenderPipeline;
  contract: ProgramContract;
  upload(name: string, image: Pick<Image, 'width' | 'height' | 'data'>, format?: string | null, sampler?: Record<string, unknown> | null): GPUTexture;
  bind(name: string, view: GPUTextureView, sampler?: Record<string, unknown> | null): void;
  setUniforms(values: Record<string, UniformValue>): void;
  /** `target`: a view of the frame (or the texture itself). A program that writes depth (the contract's
   *  `draw.depth`) needs `depth`, a view of a depth texture of the target's size, unless `target` is the
   *  texture itself (the pass then makes its own, its contents discarded). */
  encode(encoder: GPUCommandEncoder, target: GPUTextureView | GPUTexture, depth?: GPUTextureView | null): void;
  dispose(): void;
}
export function createPass(device: GPUDevice, program: ProgramContract, sources: { vertex: string; fragment: string },
                           options?: { format?: GPUTextureFormat; unfilterable?: string[];
                                       /** the depth attachment's format for a program that writes depth (default the contract's) */
                                       depthFormat?: GPUTextureFormat | null }): Pass;
