// lutao-effect.js: the AO effect's passes, parameters and uniforms, whatever the API.
import type { Contract, ProgramContract } from './lutao-bundle.js';
import type { UniformValue } from './lutao-uniforms.js';

export { uniformsFromCamera } from './lutao-uniforms.js';

export type Output = 'ao' | 'composited' | 'split';
export interface Parameters {
  /** World units: how far from a surface an occluder counts. */
  radius: number;
  /** Exponent on AO, 0..4 (0: no AO, 1: as computed). */
  intensity: number;
  /** Fraction of the radius, 0..0.5 (the SSAO variants). */
  bias: number;
  blur: boolean;
  scale: 1 | 0.5;
  output: Output;
  /** Where 'split' divides the frame, 0..1 of the width. */
  split: number;
}
/** The depth buffer's conventions; (WebGL 1) reversed Z, and orthographic with the paper's SSAO, are refused by name. */
export interface DepthConventions {
  /** A reversed depth buffer: cleared to 0, near at 1. */
  reversedZ?: boolean;
  /** three.js's logarithmicDepthBuffer: d = log2(1 + z) / log2(1 + far). */
  logarithmic?: boolean;
  /** An orthographic camera (give left, right, top, bottom instead of a field of view). */
  orthographic?: boolean;
}
export interface Camera extends DepthConventions {
  near: number;
  /** Infinity for an infinite far plane (AO then reaches aoFar). */
  far: number;
  /** Vertical field of view in degrees (three's camera.fov). */
  fovY?: number;
  /** Vertical field of view in radians (Babylon's camera.fov). */
  fovYRadians?: number;
  /** The farthest view distance that gets AO; default far, or 10^4 x near when far is Infinity. */
  aoFar?: number | null;
  /** An orthographic camera's projection, world units (three's OrthographicCamera, gl-matrix's ortho). */
  left?: number;
  right?: number;
  top?: number;
  bottom?: number;
}
export interface Step {
  pass: 'encode' | 'ssao' | 'upsample' | 'blur' | 'composite';
  out: string;
  width: number;
  height: number;
  from?: { width: number; height: number };
  inputs: Record<string, string>;
}
export const OUTPUTS: Record<Output, number>;
/** The output modes by name (as three's GTAOPass.OUTPUT). */
export const OUTPUT: { readonly AO: 'ao'; readonly COMPOSITED: 'composited'; readonly SPLIT: 'split' };
/** Each parameter as a checked property of `target` (target.radius = 3). */
export function parameterProperties<T extends object>(target: T, getParams: () => Parameters,
  setParameters: (values: Partial<Parameters>) => void, contract?: Contract | null): T & Parameters;
export const PARAMETERS: Record<keyof Parameters, Record<string, unknown>>;
export function defaults(contract?: Contract | null): Parameters;
export function checkParameters<T extends Partial<Parameters>>(values: T, contract?: Contract | null): T;
export const CONVENTIONS: Array<keyof DepthConventions>;
export function conventions<T extends object>(options: T & DepthConventions, context?: { api?: string }):
  { conventions: Required<DepthConventions>; rest: Omit<T, keyof DepthConventions> };
export function checkCamera(camera: Camera, defaults?: DepthConventions & { api?: string }):
  { near: number; far: number; fovY?: number; reversedZ: boolean; logarithmic: boolean; orthographic: boolean;
    aoFar: number | null; halfWidth?: number; halfHeight?: number };
/** Refuses an orthographic camera for a program without an orthographic mode (the paper's SSAO). */
export function checkProgram(conventions: DepthConventions, program: ProgramContract): void;
/** Refuses a 16-bit depth buffer, with the depth step it costs at the AO's far. */
export function refuseDepth16(what: string, camera: ReturnType<typeof checkCamera>, instead: string): never;
export function programs(contract: Contract, options?: { flipped?: boolean }): Record<string, string>;
export function plan(params: Parameters, width: number, height: number): Step[];
export function uniforms(step: Step, contract: ProgramContract, params: Parameters, camera: Camera,
                         conventionDefaults?: DepthConventions & { api?: string }): Record<string, UniformValue>;
export function bindings(step: Step, contract: ProgramContract): Record<string, string>;
