// lutao-bundle.js: an exported bundle loaded over fetch (contract.json, shaders/, lut.bin, noise.bin).
export interface Image {
  width: number;
  height: number;
  format: string;
  data: Uint8Array | Uint16Array;
}
/** One program's entry of contract.json `programs` (see schema/manifest.schema.json in lutao). */
export interface ProgramContract {
  shader: string;
  variant: string;
  target: 'es100' | 'es300' | 'wgsl';
  language: string;
  noise_size: number;
  /** `extensions`: the GLSL extensions a stage needs (WebGL 1 enables them before compiling). */
  stages: { vertex: { file: string; entry_point: string; extensions?: string[] };
            fragment: { file: string; entry_point: string; extensions?: string[] } };
  textures: Array<{ name: string; hlsl_name: string; image: string; sampler: Record<string, unknown>; storage: Record<string, unknown> }>;
  uniforms: { set_by: string; members: Array<{ name: string; member: string; default?: number | number[] }> };
  /** How to draw it; `depth` only where the program writes depth (HLSL SV_Depth): a WebGPU pipeline of it needs a depth attachment. */
  draw: { primitive: string; vertex_count: number; vertices: number[]; attribute_format: string;
          attribute: { name: string; location: number }; depth?: { format: string; compare: string } };
  [key: string]: unknown;
}
export interface Contract {
  ssao: string;
  programs: Record<string, ProgramContract>;
  effect: { parameters: Record<string, unknown>; [key: string]: unknown };
  lut: Record<string, unknown> | null;
  noise: Record<string, unknown>;
  [key: string]: unknown;
}
export interface BundleProgram {
  key: string;
  contract: ProgramContract;
  sources: { vertex: string; fragment: string };
}
export interface Bundle {
  contract: Contract;
  sources: Record<string, { vertex: string; fragment: string }>;
  lut: Image | null;
  noise: Image | null;
  /** `name` is shader or shader.variant; `target` es100 | es300 | wgsl. */
  program(name: string, target: 'es100' | 'es300' | 'wgsl'): BundleProgram;
}
export function loadBundle(base: URL | string): Promise<Bundle>;
/** One member of a program's uniform block, as the manifest describes it. */
export interface UniformMember {
  name: string;
  member: string;
  type?: string;
  offset: number;
  count?: number;
  stride?: number;
  matrix_order?: 'rows' | 'columns';
  matrix_stride?: number;
  default?: number | number[];
}
/** A matrix given row after row (as HLSL writes it) as the columns its program reads. */
export function matrixColumns(type: string, order: 'rows' | 'columns' | undefined, values: number[]): number[][];
/** The block's bytes from named values (arrays flattened element after element), by the layout above. */
export function packUniformBlock(members: UniformMember[], values: Record<string, number | number[]>,
                                 size: number): Float32Array;
