// Beyond the paper: a ground-truth AO in the spirit of XeGTAO (Jimenez et al. 2016, "Practical
// Realtime Strategies for Accurate Indirect Occlusion") on the same G-buffer. Per pixel, SLICES
// screen directions rotated by the noise texture; in each slice, STEPS points on both sides find the
// two horizons (the largest cosines to the view vector, faded to the slice's lowest horizon by a
// distance falloff); the visible arc between them is integrated against the cosine to the normal
// projected into the slice. Positions are rebuilt in view space (units of far).
#include "horizon.hlsli"

#ifndef SLICES
#define SLICES 4
#endif
#if SLICES < 1 || SLICES > 32
#error SLICES must be 1..32
#endif
#ifndef STEPS
#define STEPS 4
#endif
#if STEPS < 1 || STEPS > 32
#error STEPS must be 1..32
#endif
#define PI 3.14159265359
#define HALF_PI 1.57079632679


// The horizon cosine a sample at `suv` gives, faded towards `low` beyond the radius. Past the
// screen's edge the sample is the edge texel where that texel is (suv clamped to the edge texels'
// centres), not the edge's depth moved off-screen, a wall that was not there (as hbao's).
float HorizonCos(float2 suv, float3 p, float3 view, float low, float inv_reach2)
{
    float2 cuv = clamp(suv, 0.5 * _CameraParams.zw, 1.0 - 0.5 * _CameraParams.zw);
    float3 delta = ViewPosition(cuv, DecodeFloatRG(tex2D(_CameraDepthNormalsTexture, cuv).zw)) - p;
    float len2 = dot(delta, delta);
    float shc = dot(delta, view) / sqrt(len2 + 1e-12);
    float weight = saturate(1.0 - len2 * inv_reach2);
    return lerp(low, shc, weight);
}

float4 main(v2f pixel) : SV_Target
{
    float2 uv = pixel.scrPos.xy;
    float depth;
    float3 normal;
    DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, uv), depth, normal);
    float3 p = ViewPosition(uv, depth);
    float3 view = ViewVector(p);
    float2 unit = NoiseDirection(uv);
    float radius = _SampleRange * (1.0 / 2048.0) / ViewScale(depth);    // screen UV per unit of the radius
    float reach = _Area * (1.0 / 2048.0);                   // the radius in units of far
    float inv_reach2 = 1.0 / (reach * reach);
    float turn_c = cos(PI / SLICES);
    float turn_s = sin(PI / SLICES);
    float visibility = 0.0;
    for (int k = 0; k < SLICES; k++)
    {
        float3 direction = float3(unit, 0.0);
        float3 ortho = direction - dot(direction, view) * view;
        float3 axis = normalize(cross(ortho, view));
        float3 projected = normal - axis * dot(normal, axis);
        float projected_len = length(projected);
        float sign_n = dot(ortho, projected) >= 0.0 ? 1.0 : -1.0;
        float cos_n = saturate(dot(projected, view) / projected_len);
        float n = sign_n * acos(cos_n);
        float low0 = cos(n + HALF_PI);
        float low1 = cos(n - HALF_PI);
        float hc0 = low0;
        float hc1 = low1;
        for (int s = 1; s <= STEPS; s++)
        {
            float2 off = unit * radius * (float(s) / STEPS);
            hc0 = max(hc0, HorizonCos(uv + off, p, view, low0, inv_reach2));
            hc1 = max(hc1, HorizonCos(uv - off, p, view, low1, inv_reach2));
        }
        // A cosine rounded past 1 would make acos NaN: clamp it first.
        float h0 = n + clamp(-acos(clamp(hc1, -1.0, 1.0)) - n, -HALF_PI, HALF_PI);
        float h1 = n + clamp(acos(clamp(hc0, -1.0, 1.0)) - n, -HALF_PI, HALF_PI);
        float arc0 = (cos_n + 2.0 * h0 * sin(n) - cos(2.0 * h0 - n)) * 0.25;
        float arc1 = (cos_n + 2.0 * h1 * sin(n) - cos(2.0 * h1 - n)) * 0.25;
        visibility += projected_len * (arc0 + arc1);
        unit = float2(turn_c * unit.x - turn_s * unit.y, turn_s * unit.x + turn_c * unit.y);
    }
    // The background (depth past far) is open, as in hbao.hlsl: the sky is 1, not the few hundredths
    // its own flat "horizon" of sky texels would take off it.
    float ao = max(saturate(visibility / SLICES), 1.0 - step(depth, 1.0));
    return float4(ao, ao, ao, 1.0);
}
