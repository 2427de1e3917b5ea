// lutao-uniforms.js -- the uniforms of a lutao program from the camera and the AO radius, by the
// formulas of the manifest's contract (hlsl_src/contract.toml): radius R in world units, near/far
// and the vertical field of view (degrees) of the camera that rendered the G-buffer, width/height the
// pass's output size in pixels. No dependencies.
//
// The depth buffer's convention: `reversedZ` (cleared to 0, near at 1), `far: Infinity` (an
// infinite far plane; the AO then reaches `aoFar`, default 10^4 x near), `logarithmic` (three.js's
// logarithmicDepthBuffer: d = log2(1 + z) / log2(1 + far)). WebGL's [-1, 1] and WebGPU's [0, 1]
// clip depth give the same window depth and need nothing. `aoFar` (< far) ends the AO nearer than far.
// `orthographic` (with the view's `halfWidth`, `halfHeight` in world units instead of fovY): its
// depth is linear in window depth, reversed or not, and its positions do not scale with depth.

// The farthest view distance that gets AO: the G-buffer's depth unit (its "far").
export function aoFarOf({ near, far, aoFar = null }) {
  if (aoFar != null) return Number.isFinite(far) ? Math.min(aoFar, far) : aoFar;
  return Number.isFinite(far) ? far : near * 1e4;
}

// _ZBufferParams (gbuffer_encode.hlsl): window depth d to view distance / unit, for each convention.
export function zBufferParams({ near, far, reversedZ = false, logarithmic = false, aoFar = null, orthographic = false }) {
  const unit = aoFarOf({ near, far, aoFar });
  const rev = reversedZ ? 1.0 : 0.0;
  if (logarithmic) return [1.0 / unit, 0.0, Math.log2(far + 1.0), rev];
  if (orthographic) {
    // d = (z - near) / (far - near), reversed d = (far - z) / (far - near): z / unit = x d + y (z < 0 says linear).
    const range = (far - near) / unit;
    return reversedZ ? [-range, far / unit, -1.0, 1.0] : [range, near / unit, -1.0, 0.0];
  }
  if (!Number.isFinite(far)) {
    // d = 1 - near / z (reversed: d = near / z): z / unit = 1 / (x d + y).
    return reversedZ ? [unit / near, 0.0, 0.0, 1.0] : [-unit / near, unit / near, 0.0, 0.0];
  }
  const s = unit / far;       // z / unit = (z / far) * (far / unit)
  return reversedZ ? [(far / near - 1.0) * s, s, 0.0, 1.0] : [(1.0 - far / near) * s, (far / near) * s, 0.0, 0.0];
}

export function uniformsFromCamera({ near, far, fovY, radius, width, height, falloffFraction = 0.02,
                                     aoWidth = null, aoHeight = null, reversedZ = false, logarithmic = false,
                                     aoFar = null, orthographic = false, halfWidth = null, halfHeight = null },
                                   program = null) {
  const noiseSize = program ? program.noise_size : 16;
  const unit = aoFarOf({ near, far, aoFar });
  // The frustum's half extents at unit depth (perspective), or the view's in units of far (orthographic).
  const ty = orthographic ? halfHeight / unit : Math.tan((fovY * Math.PI) / 360.0);
  const tx = orthographic ? halfWidth / unit : (ty * width) / height;
  const out = {
    _ProjectionParams: [1.0, near, unit, 1.0 / unit],
    // A radius of R is R / (2 unit ty) of the screen height at unit depth (perspective) or at every depth.
    _SampleRange: (2048.0 * radius) / (2.0 * unit * ty),
    _Area: (2048.0 * radius) / unit,
    _Falloff: (2048.0 * falloffFraction * radius) / unit,
    _NoiseFactor: width / noiseSize,
  };
  const aw = aoWidth ?? width;
  const ah = aoHeight ?? height;
  out._AOTexelSize = [1.0 / aw, 1.0 / ah, aw, ah];
  // The G-buffer adapter's: window depth to linear 0..1 depth, and the frustum at unit depth.
  out._ZBufferParams = zBufferParams({ near, far, reversedZ, logarithmic, aoFar, orthographic });
  out._CameraParams = [tx, ty, 1.0 / width, 1.0 / height];
  out._Orthographic = orthographic ? 1.0 : 0.0;
  return out;
}
