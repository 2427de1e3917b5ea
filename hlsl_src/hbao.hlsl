// Beyond the paper: a horizon-based AO on the same G-buffer (the paper's future work names HBAO).
// In DIRECTIONS screen directions, rotated per pixel by the noise texture, march STEPS points out to
// the projected radius and keep the highest horizon above the tangent plane -- the largest cosine
// between the normal and the vector to a sample, less a bias against self-occlusion -- weighted by a
// falloff that fades occluders farther than the radius; AO is one minus the mean over directions.
// Positions are rebuilt in view space (units of far), so the radius is a true 3D distance.
#include "horizon.hlsli"

#ifndef DIRECTIONS
#define DIRECTIONS 4
#endif
#if DIRECTIONS < 1 || DIRECTIONS > 32
#error DIRECTIONS must be 1..32
#endif
#ifndef STEPS
#define STEPS 4
#endif
#if STEPS < 1 || STEPS > 32
#error STEPS must be 1..32
#endif
// DIRECTION_FROM_NOISE 1: the first direction is the noise texel's normalized RG (a random unit
// vector), the next ones turned by a constant rotation -- no sin/cos per pixel.
#ifndef DIRECTION_FROM_NOISE
#define DIRECTION_FROM_NOISE 0
#endif
#if DIRECTION_FROM_NOISE != 0 && DIRECTION_FROM_NOISE != 1
#error DIRECTION_FROM_NOISE must be 0 or 1
#endif
// OUTPUT_DEPTH 1: write (AO, linear depth) for a half-resolution pass, so that the upsample
// (ao_upsample.hlsl) reads both with one bilinear fetch.
#ifndef OUTPUT_DEPTH
#define OUTPUT_DEPTH 0
#endif
#if OUTPUT_DEPTH != 0 && OUTPUT_DEPTH != 1
#error OUTPUT_DEPTH must be 0 or 1
#endif
#define HORIZON_BIAS 0.1

float4 main(v2f pixel) : SV_Target
{
    float2 uv = pixel.scrPos.xy;
    float depth;
    float3 normal;
    DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, uv), depth, normal);
    float3 p = ViewPosition(uv, depth);
    float radius = _SampleRange * (1.0 / 2048.0) / depth;    // screen UV per unit of the radius
    float reach = _Area * (1.0 / 2048.0);                   // the radius in units of far
    float inv_reach2 = 1.0 / (reach * reach);
    float occlusion = 0.0;
#if DIRECTION_FROM_NOISE
    float2 unit = NoiseDirection(uv);
    float turn_c = cos(TWO_PI / DIRECTIONS);
    float turn_s = sin(TWO_PI / DIRECTIONS);
#else
    float angle0 = tex2D(_NoiseTex, uv * _NoiseFactor).r * TWO_PI;
#endif
    for (int d = 0; d < DIRECTIONS; d++)
    {
#if DIRECTION_FROM_NOISE
        float2 dir = unit * radius;
        unit = float2(turn_c * unit.x - turn_s * unit.y, turn_s * unit.x + turn_c * unit.y);
#else
        float a = angle0 + float(d) * (TWO_PI / DIRECTIONS);
        float2 dir = float2(cos(a), sin(a)) * radius;
#endif
        float horizon = 0.0;
        for (int s = 1; s <= STEPS; s++)
        {
            float2 suv = uv + dir * (float(s) / STEPS);
            float3 v = ViewPosition(suv, DecodeFloatRG(tex2D(_CameraDepthNormalsTexture, suv).zw)) - p;
            float len2 = dot(v, v);
            float falloff = saturate(1.0 - len2 * inv_reach2);
            float h = (dot(normal, v) * rsqrt(len2 + 1e-12) - HORIZON_BIAS) * falloff;
            horizon = max(horizon, h);
        }
        occlusion += horizon;
    }
    float ao = 1.0 - occlusion / DIRECTIONS;
#if OUTPUT_DEPTH
    return float4(ao, depth, 0.0, 1.0);
#else
    return float4(ao, ao, ao, 1.0);
#endif
}
