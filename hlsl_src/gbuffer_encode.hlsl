// The G-buffer adapter: an engine's own depth buffer (and view-space normals, or none) to Unity's
// DepthNormals encoding that the SSAO passes read as _CameraDepthNormalsTexture. three.js,
// Babylon.js, WebGPU and URP render depth, not this encoding; run this pass first.
// NORMALS_FROM_DEPTH 1 rebuilds the normals from depth alone: from the neighbour on the side whose
// depth is closer, so that a depth edge does not bend a surface's normal.
#include "fullscreen.hlsli"
#include "depthnormals.hlsli"

#ifndef NORMALS_FROM_DEPTH
#define NORMALS_FROM_DEPTH 0
#endif
#if NORMALS_FROM_DEPTH != 0 && NORMALS_FROM_DEPTH != 1
#error NORMALS_FROM_DEPTH must be 0 or 1
#endif
// FLIP_Y 1: the engine's depth (and normals) are stored top row first -- WebGPU's own order, while
// every lutao pass reads and writes row 0 as the bottom. The inputs are read mirrored, so the
// encoded G-buffer is in lutao's order; ao_composite.flipped turns the result back.
#ifndef FLIP_Y
#define FLIP_Y 0
#endif
#if FLIP_Y != 0 && FLIP_Y != 1
#error FLIP_Y must be 0 or 1
#endif

sampler2D _DepthTex;        // window depth 0..1 (see _ZBufferParams)
#if !NORMALS_FROM_DEPTH
sampler2D _NormalTex;       // view-space normal * 0.5 + 0.5, +z towards the camera
#endif
// Window depth d to linear 0..1 depth (view distance / far, far being the AO's depth unit):
//   z = 0: 1 / (x d + y), every hyperbolic depth buffer -- standard (1 - far/near, far/near), reversed
//          (far/near - 1, 1), an infinite far plane (-far/near, far/near), reversed infinite (far/near, 0);
//   z > 0: (exp2(d z) - 1) x, a logarithmic depth buffer (three.js: z = log2(far + 1), x = 1 / far);
//   z < 0: x d + y, an orthographic projection, whose depth is linear -- standard ((far - near)/far,
//          near/far), reversed (-(far - near)/far, 1).
// w: where the cleared depth is -- 0: d = 1 (standard), 1: d = 0 (reversed). The clip-space
// convention ([-1, 1] in WebGL, [0, 1] in WebGPU) does not change window depth.
float4 _ZBufferParams;
float _Orthographic;        // 1: an orthographic camera, 0: a perspective one (before a float4: horizon.hlsli)
float4 _CameraParams;       // as horizon.hlsli: the frustum at unit depth (orthographic: the half extents)

// Unclamped: beyond the AO's far (an infinite far plane) it exceeds 1, at the cleared depth of an
// infinite projection it is huge (the denominator's floor keeps it finite, never inf or NaN).
float LinearRaw(float d)
{
    float affine = _ZBufferParams.x * d + _ZBufferParams.y;
    float hyperbolic = 1.0 / max(affine, 1e-20);
    float logarithmic = (exp2(d * _ZBufferParams.z) - 1.0) * _ZBufferParams.x;
    return _ZBufferParams.z > 0.0 ? logarithmic : (_ZBufferParams.z < 0.0 ? affine : hyperbolic);
}

// Clamped to far: a neighbour in the sky stands at far, as a finite projection's sky does.
float Linear01(float d)
{
    return min(LinearRaw(d), 1.0);
}

// The cleared depth (nothing drawn), or a point past the AO's far: no AO there.
bool IsSky(float d)
{
    bool cleared = _ZBufferParams.w > 0.5 ? d <= 0.0 : d >= 1.0;
    return cleared || LinearRaw(d) >= 1.0;
}

// Where the engine's texture holds the point `uv` of lutao's bottom-up screen.
float2 EngineUV(float2 uv)
{
#if FLIP_Y
    return float2(uv.x, 1.0 - uv.y);
#else
    return uv;
#endif
}

#if NORMALS_FROM_DEPTH
// View-space position in units of far; the camera looks down -z. Through a perspective the extent
// grows with z, through an orthographic projection it does not (horizon.hlsli's ViewScale).
float3 ViewPosition(float2 uv)
{
    float z = Linear01(tex2D(_DepthTex, EngineUV(uv)).r);
    return float3((uv * 2.0 - 1.0) * _CameraParams.xy * lerp(z, 1.0, _Orthographic), -z);
}

float3 Closer(float3 p, float3 a, float3 b)
{
    // a = forward neighbour - p, b = p - backward neighbour: take the smaller depth step.
    return abs(a.z) < abs(b.z) ? a : b;
}
#endif

float4 main(v2f pixel) : SV_Target
{
    float2 uv = pixel.scrPos.xy;
    float d = tex2D(_DepthTex, EngineUV(uv)).r;
    float depth = Linear01(d);
    bool sky = IsSky(d);
#if NORMALS_FROM_DEPTH
    float3 p = ViewPosition(uv);
    float2 dx = float2(_CameraParams.z, 0.0);
    float2 dy = float2(0.0, _CameraParams.w);
    float3 tx = Closer(p, ViewPosition(uv + dx) - p, p - ViewPosition(uv - dx));
    float3 ty = Closer(p, ViewPosition(uv + dy) - p, p - ViewPosition(uv - dy));
    float3 n = normalize(cross(tx, ty));
#else
    float3 n = normalize(tex2D(_NormalTex, EngineUV(uv)).xyz * 2.0 - 1.0);
#if FLIP_Y
    n.y = -n.y;       // a view-space normal of the mirrored image
#endif
#endif
    // Nothing drawn there: Unity's clear colour of DepthNormals. A select, not an early return, so
    // that every texture fetch stays in uniform control flow (WGSL requires it).
    // In a float target (the engine path keeps full precision) the same encoding decodes to depth
    // within float32 rounding: DecodeFloatRG(EncodeFloatRG(v)) = frac(v) exactly in real arithmetic.
    return sky ? float4(0.5, 0.5, 1.0, 1.0) : EncodeDepthNormal(depth, n);
}
