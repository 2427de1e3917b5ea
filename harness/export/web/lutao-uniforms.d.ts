// lutao-uniforms.js: a program's uniforms from the camera and the AO radius (contract.json formulas).
export interface CameraUniformInputs {
  near: number;
  far: number;
  /** Vertical field of view in degrees. */
  fovY: number;
  /** World units. */
  radius: number;
  width: number;
  height: number;
  falloffFraction?: number;
  aoWidth?: number | null;
  aoHeight?: number | null;
  reversedZ?: boolean;
}
export type UniformValue = number | number[];
export function uniformsFromCamera(camera: CameraUniformInputs, program?: { noise_size: number } | null): Record<string, UniformValue>;
