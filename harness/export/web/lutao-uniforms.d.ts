// lutao-uniforms.js: a program's uniforms from the camera and the AO radius (contract.json formulas).
export interface CameraUniformInputs {
  near: number;
  far: number;
  /** Vertical field of view in degrees (a perspective camera). */
  fovY?: number;
  /** World units. */
  radius: number;
  width: number;
  height: number;
  falloffFraction?: number;
  aoWidth?: number | null;
  aoHeight?: number | null;
  reversedZ?: boolean;
  logarithmic?: boolean;
  /** The farthest view distance that gets AO (the G-buffer's depth unit); default far, or 10^4 x near. */
  aoFar?: number | null;
  /** An orthographic camera: give the view's half extents (world units) instead of fovY. */
  orthographic?: boolean;
  halfWidth?: number | null;
  halfHeight?: number | null;
}
export type UniformValue = number | number[];
export function uniformsFromCamera(camera: CameraUniformInputs, program?: { noise_size: number } | null): Record<string, UniformValue>;
export function aoFarOf(camera: { near: number; far: number; aoFar?: number | null }): number;
export function zBufferParams(camera: { near: number; far: number; reversedZ?: boolean; logarithmic?: boolean;
                                        aoFar?: number | null; orthographic?: boolean }): [number, number, number, number];
