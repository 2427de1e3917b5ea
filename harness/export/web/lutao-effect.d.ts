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
export interface Camera {
  near: number;
  far: number;
  /** Vertical field of view in degrees (three's camera.fov). */
  fovY?: number;
  /** Vertical field of view in radians (Babylon's camera.fov). */
  fovYRadians?: number;
  reversedZ?: boolean;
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
export const PARAMETERS: Record<keyof Parameters, Record<string, unknown>>;
export function defaults(contract?: Contract | null): Parameters;
export function checkParameters<T extends Partial<Parameters>>(values: T, contract?: Contract | null): T;
export function checkCamera(camera: Camera): { near: number; far: number; fovY: number; reversedZ: boolean };
export function programs(contract: Contract, options?: { flipped?: boolean }): Record<string, string>;
export function plan(params: Parameters, width: number, height: number): Step[];
export function uniforms(step: Step, contract: ProgramContract, params: Parameters, camera: Camera): Record<string, UniformValue>;
export function bindings(step: Step, contract: ProgramContract): Record<string, string>;
