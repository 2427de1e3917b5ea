// lutao-effect.js -- what an AO effect is, whatever the API: its passes, its parameters (world units,
// with the ranges of contract.json's `effect`), and each pass's uniforms from the parameters and the
// camera. No dependencies and no graphics calls: lutao-webgl.js, lutao-webgpu.js, lutao-three.js and
// lutao-babylon.js draw what this module plans.
//
//   depth (the engine's) --encode--> G-buffer (DepthNormals) --ssao at scale--> AO
//     [--upsample when scale < 1] [--blur when blur] --composite (intensity, output mode)--> frame

import { uniformsFromCamera } from './lutao-uniforms.js';

export { uniformsFromCamera };

export const OUTPUTS = { ao: 0, composited: 1, split: 2 };
// The output modes by name, as three's GTAOPass.OUTPUT: `pass.output = OUTPUT.AO`.
export const OUTPUT = Object.freeze({ AO: 'ao', COMPOSITED: 'composited', SPLIT: 'split' });

// The parameters a user sets, their defaults and ranges (contract.json `effect.parameters` when the
// bundle has it; these are the same values, for callers without a bundle).
export const PARAMETERS = {
  radius: { default: 0.5, min: 1e-6, unit: 'world units', doc: 'how far an occluder counts' },
  intensity: { default: 1.0, min: 0.0, max: 4.0, unit: 'exponent on AO', doc: '0: no AO, 1: as computed, 2: darker' },
  bias: { default: 0.02, min: 0.0, max: 0.5, unit: 'fraction of the radius',
          doc: 'depth differences below bias * radius do not occlude (SSAO variants; the horizon variants fix theirs at compile time)' },
  blur: { default: true, unit: 'on/off', doc: "the 4x4 depth-aware blur after the AO pass (the noise tile's pattern)" },
  scale: { default: 1.0, values: [1.0, 0.5], unit: 'of the frame', doc: 'AO resolution; 0.5 is upsampled depth-aware' },
  output: { default: 'composited', values: Object.keys(OUTPUTS), doc: 'ao: AO alone; composited: colour x AO; split: left colour, right composited' },
  split: { default: 0.5, min: 0.0, max: 1.0, unit: 'of the width', doc: "where 'split' divides the frame" },
};

export function defaults(contract = null) {
  const p = contract?.effect?.parameters ?? PARAMETERS;
  return Object.fromEntries(Object.entries(p).map(([k, v]) => [k, v.default]));
}

// Refuse a value a user could not have meant, naming it: a silent clamp is how a radius gets ignored.
export function checkParameters(values, contract = null) {
  const spec = contract?.effect?.parameters ?? PARAMETERS;
  for (const [k, v] of Object.entries(values)) {
    const s = spec[k];
    if (!s) throw new Error(`lutao: unknown parameter ${k}; parameters: ${Object.keys(spec).join(', ')}`);
    if (s.values) {
      if (!s.values.includes(v)) throw new Error(`lutao: ${k} = ${JSON.stringify(v)}; valid: ${s.values.map((x) => JSON.stringify(x)).join(', ')}`);
    } else if (typeof s.default === 'boolean') {
      if (typeof v !== 'boolean') throw new Error(`lutao: ${k} must be true or false, got ${JSON.stringify(v)}`);
    } else if (typeof v !== 'number' || !Number.isFinite(v) || v < (s.min ?? -Infinity) || v > (s.max ?? Infinity)) {
      throw new Error(`lutao: ${k} = ${JSON.stringify(v)}; it must be a number in [${s.min ?? '-inf'}, ${s.max ?? 'inf'}]` +
                      `${s.unit ? ` (${s.unit})` : ''}`);
    }
  }
  return values;
}

// The depth conventions an effect is made for, taken out of its options (or read from the engine):
// `reversedZ` (a reversed depth buffer: cleared to 0, near at 1), `logarithmic` (three.js's
// logarithmicDepthBuffer), `orthographic` (an orthographic camera: linear depth, positions that do not
// scale with depth). A convention lutao cannot handle is refused here, at construction, by name --
// never drawn as black or no AO.
export const CONVENTIONS = ['reversedZ', 'logarithmic', 'orthographic'];

export function conventions(options = {}, { api = '' } = {}) {
  const out = {};
  const rest = {};
  for (const [k, v] of Object.entries(options)) {
    if (CONVENTIONS.includes(k)) {
      if (typeof v !== 'boolean') throw new Error(`lutao: ${k} must be true or false, got ${JSON.stringify(v)}`);
      out[k] = v;
    } else rest[k] = v;
  }
  const c = { reversedZ: !!out.reversedZ, logarithmic: !!out.logarithmic, orthographic: !!out.orthographic };
  refuse(c, api);
  return { conventions: c, rest };
}

function refuse(c, api) {
  if (c.logarithmic && c.reversedZ) {
    throw new Error('lutao: a logarithmic depth buffer with reversed Z is not a convention any engine writes ' +
                    '(three.js ignores logarithmicDepthBuffer when reversedDepthBuffer is on); give one of them');
  }
  if (c.reversedZ && api === 'webgl1') {
    throw new Error('lutao: reversed Z on WebGL 1 is refused: WebGL 1 has no EXT_clip_control and no float depth ' +
                    'buffer, so a reversed depth buffer there only loses precision; use a standard depth buffer or WebGL 2');
  }
}

// A camera as lutao needs it: near, far, and the vertical field of view in DEGREES (three's
// camera.fov) or radians (`fovYRadians`, Babylon's camera.fov). A value that reads like radians in
// `fovY` is refused: that trap gives plausible-looking, wrong AO. `far` may be Infinity (an infinite
// far plane: the AO reaches `aoFar`, default 10^4 x near). `defaults`: the effect's conventions,
// which the camera's own reversedZ / logarithmic / orthographic (when given) replace. An
// orthographic camera gives its projection's `left`, `right`, `top`, `bottom` (world units, as
// three's OrthographicCamera and gl-matrix's ortho take them) instead of a field of view.
export function checkCamera(camera, defaults = {}) {
  const { near, far } = camera;
  const c = { reversedZ: !!(camera.reversedZ ?? defaults.reversedZ), logarithmic: !!(camera.logarithmic ?? defaults.logarithmic),
              orthographic: !!(camera.orthographic ?? defaults.orthographic) };
  refuse(c, defaults.api ?? '');
  if (!(near > 0 && far > near)) throw new Error(`lutao: camera near ${near}, far ${far}: need 0 < near < far (far may be Infinity)`);
  if (c.logarithmic && !Number.isFinite(far)) throw new Error('lutao: a logarithmic depth buffer needs a finite far');
  const aoFar = camera.aoFar ?? null;
  if (aoFar !== null && !(aoFar > near)) throw new Error(`lutao: camera aoFar ${aoFar}: need aoFar > near`);
  const base = { near, far, reversedZ: c.reversedZ, logarithmic: c.logarithmic, orthographic: c.orthographic, aoFar };
  if (c.orthographic) return { ...base, ...orthoExtents(camera) };
  let fovY = camera.fovY;
  if (fovY === undefined && camera.fovYRadians !== undefined) fovY = (camera.fovYRadians * 180) / Math.PI;
  if (!(fovY > 0 && fovY < 180)) throw new Error(`lutao: camera fovY ${fovY}: give degrees in (0, 180), or fovYRadians`);
  if (fovY < 3.2) {
    throw new Error(`lutao: camera fovY = ${fovY} looks like radians; fovY is in degrees (three's camera.fov), ` +
                    'pass fovYRadians for radians (Babylon\'s camera.fov)');
  }
  return { ...base, fovY };
}

// An orthographic camera's half extents from its projection's left/right/top/bottom; an infinite far
// plane has no orthographic projection (its depth is linear in z), so it is refused with them.
function orthoExtents(camera) {
  const { left, right, top, bottom, far } = camera;
  if (![left, right, top, bottom].every(Number.isFinite) || !(right > left && top > bottom)) {
    throw new Error(`lutao: an orthographic camera needs its projection's left < right and bottom < top (world units), ` +
                    `got left ${left}, right ${right}, bottom ${bottom}, top ${top}`);
  }
  if (!Number.isFinite(far)) throw new Error('lutao: an orthographic camera needs a finite far (its depth is linear in z)');
  return { halfWidth: (right - left) / 2, halfHeight: (top - bottom) / 2 };
}

// The AO program must rebuild orthographic positions itself: the horizon programs (hbao, gtao) take
// _Orthographic; the paper's SSAO (ssao_lut, ssao_reflect) keeps the paper's perspective radius
// (_SampleRange / depth), so an orthographic camera is refused for it, naming what works.
export function checkProgram(conventions, program) {
  if (!conventions.orthographic) return;
  const has = program.uniforms?.members?.some((m) => m.member === '_Orthographic');
  if (!has) {
    throw new Error(`lutao: an orthographic camera with ${program.shader}${program.variant === 'default' ? '' : '.' + program.variant}: ` +
                    "the paper's SSAO divides its radius by depth, as a perspective does, and has no orthographic " +
                    'mode; export hbao or gtao (lutao export --variant hbao.d8) for an orthographic view');
  }
}

// A 16-bit depth buffer, refused with what it costs: window depth steps by 1/65536 of its range, so
// view depth steps by z^2 (1/near - 1/far) / 65536 through a perspective ((far - near) / 65536 through
// an orthographic projection) -- at the AO's far, on flat faces, bands and contour rings (measured in
// WebGL 2: mean AO 0.926 on open floor that should be 0.997). `cam`: a checkCamera() result.
export function refuseDepth16(what, cam, instead) {
  const far = Number.isFinite(cam.far) ? cam.far : (cam.aoFar ?? cam.near * 1e4);
  const step = cam.orthographic ? (far - cam.near) / 65536 : (far * far * (1 / cam.near - 1 / far)) / 65536;
  throw new Error(`lutao: ${what} steps by 1/65536 of the depth range: ${step.toPrecision(2)} world units of depth ` +
                  `at ${far} (near ${cam.near}), bands and contours in the AO; use ${instead}`);
}

// The programs of the effect for `target` (es100 | es300 | wgsl): contract.json `effect`.
export function programs(contract, { flipped = false } = {}) {
  const e = contract.effect;
  if (!e) throw new Error('lutao: this bundle has no `effect` in contract.json; export it again with lutao export');
  const pick = (name) => (flipped && e.flipped?.[name]) || e[name];
  return { encode: pick('encode'), encodeNormals: pick('encode_normals'), ssao: contract.ssao, upsample: e.upsample,
           blur: e.blur, composite: pick('composite') };
}

// The passes to draw for these parameters, each with its inputs and output size: an API module makes
// one draw of each, in order. `width`/`height` are the frame's.
export function plan(params, width, height) {
  const aoW = Math.max(1, Math.round(width * params.scale));
  const aoH = Math.max(1, Math.round(height * params.scale));
  const steps = [{ pass: 'encode', out: 'gbuffer', width, height, inputs: { _DepthTex: 'depth', _NormalTex: 'normal' } }];
  steps.push({ pass: 'ssao', out: 'ao', width: aoW, height: aoH, inputs: { _CameraDepthNormalsTexture: 'gbuffer' } });
  let ao = 'ao';
  if (params.scale < 1) {
    steps.push({ pass: 'upsample', out: 'ao_full', width, height, from: { width: aoW, height: aoH },
                 inputs: { _CameraDepthNormalsTexture: 'gbuffer', _AOTex: 'ao' } });
    ao = 'ao_full';
  }
  if (params.blur) {
    steps.push({ pass: 'blur', out: 'ao_blurred', width, height, from: { width, height },
                 inputs: { _CameraDepthNormalsTexture: 'gbuffer', _AOTex: ao } });
    ao = 'ao_blurred';
  }
  steps.push({ pass: 'composite', out: 'frame', width, height, inputs: { _AOTex: ao, _ColorTex: 'color' } });
  return steps;
}

// The uniforms of one step of the plan for one program's contract.
export function uniforms(step, contract, params, camera, conventionDefaults = {}) {
  const cam = checkCamera(camera, conventionDefaults);
  if (step.pass === 'ssao') checkProgram(cam, contract);
  const u = uniformsFromCamera({ ...cam, radius: params.radius, width: step.width, height: step.height,
                                 falloffFraction: params.bias, aoWidth: step.from?.width ?? null,
                                 aoHeight: step.from?.height ?? null }, contract);
  u._AOParams = [params.intensity, OUTPUTS[params.output], params.split, 0];
  return u;
}

// Which texture slots of a program a plan step fills, and from which named image.
export function bindings(step, contract) {
  const out = {};
  for (const t of contract.textures) {
    const from = step.inputs[t.hlsl_name];
    if (from) out[t.hlsl_name] = from;
  }
  return out;
}

// Each parameter as a property of `target` (`pass.radius = 3`, as GTAOPass and SSAO2 take theirs),
// checked as setParameters checks it: a value out of range throws, never clamps in silence.
export function parameterProperties(target, getParams, setParameters, contract = null) {
  const spec = contract?.effect?.parameters ?? PARAMETERS;
  for (const k of Object.keys(spec)) {
    Object.defineProperty(target, k, { enumerable: true, configurable: false,
                                       get: () => getParams()[k], set: (v) => setParameters({ [k]: v }) });
  }
  return target;
}

// `obj` behind a Proxy whose writes to a property it does not have throw, naming it -- in strict and
// sloppy code alike (a sealed object only throws in strict code): `ao.raduis = 3` is an error.
export function guarded(obj, what) {
  return new Proxy(obj, {
    set(target, key, value, receiver) {
      if (!(key in target)) {
        throw new Error(`lutao: ${what} has no property ${String(key)}; its parameters: ${Object.keys(PARAMETERS).join(', ')}`);
      }
      return Reflect.set(target, key, value, receiver);
    },
  });
}
