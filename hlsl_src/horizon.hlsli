// What the horizon-based passes (hbao.hlsl, gtao.hlsl) share beyond the SSAO declarations: the
// noise texture that rotates their directions, and view-space positions rebuilt from depth.
#ifndef LUTAO_HORIZON_HLSLI
#define LUTAO_HORIZON_HLSLI

#include "ssao_common.hlsli"

#define TWO_PI 6.28318530718

sampler2D _NoiseTex;
float _NoiseFactor;
// Declared before _CameraParams: a block then ends on a float4, whose size std140 and WGSL round
// to 16 bytes as the manifest counts it (a trailing float would leave 12 bytes the driver adds).
float _Orthographic;       // 1: an orthographic camera, 0: a perspective one
// Perspective: (tan(fov_y/2) * width/height, tan(fov_y/2), 1/width, 1/height); orthographic: the
// view's half width and half height in units of far, then the same texel size.
float4 _CameraParams;

// How a view-space extent at `depth` scales _CameraParams.xy: by the depth through a perspective
// (the frustum widens with distance), by 1 through an orthographic projection (it does not). The
// screen radius divides by it, so an orthographic view's radius is the same at every depth.
float ViewScale(float depth)
{
    return lerp(depth, 1.0, _Orthographic);
}

// A position in view space, in units of far; the camera looks down -z. Affine in depth: the view
// ray through uv is ViewPosition(uv, t), from the eye (perspective) or the image plane (orthographic).
float3 ViewPosition(float2 uv, float depth)
{
    return float3((uv * 2.0 - 1.0) * _CameraParams.xy * ViewScale(depth), -depth);
}

// The unit vector from the view-space point p towards the camera: to the eye (perspective), or +z
// (orthographic, where every view ray is parallel to the axis).
float3 ViewVector(float3 p)
{
    float3 v = lerp(-p, float3(0.0, 0.0, 1.0), _Orthographic);
    return v * rsqrt(dot(v, v));
}

// The noise texel's RG as a random unit direction (the tile repeats _NoiseFactor times).
float2 NoiseDirection(float2 uv)
{
    return normalize(tex2D(_NoiseTex, uv * _NoiseFactor).rg * 2.0 - 1.0);
}

#endif
