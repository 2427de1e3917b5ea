// Beyond the paper: a horizon-based AO on the same G-buffer (the paper's future work names HBAO).
// In DIRECTIONS screen directions, rotated per pixel by the noise texture, march STEPS points out to
// the radius and keep each direction's horizon; AO is one minus the mean occluded part of the
// hemisphere. Calibrated by construction against the ground truth's definition (scene.py: uniform
// rays over the normal's hemisphere, a hit counts within the radius R) -- issue 28:
// - A screen direction and the eye span a plane through the view vector V (the view-aligned slice),
//   and these slices part the sphere of directions about V; in the slice's half-plane on one side,
//   at angle theta from V, the solid angle is sin(theta) dtheta dphi, so the uniform-hemisphere
//   fraction a horizon at theta_h hides there is cos(theta_h) - cos(theta_t), theta_t being where the
//   slice meets the tangent plane. No projected-normal weight: uniform, not cosine, weighting (GTAO's
//   slice integral is the cosine one).
// - Distance limit R, as ground truth: full weight within R, fading to none over one step beyond it,
//   since a sample stands for its step of the march (an occluder seen one step past R has its near
//   part within R).
// - Each sample lies on the slice: the view ray through the sample's uv, cut by the tangent plane of
//   the texel it reads (its depth and normal), not the texel's depth at an off-centre uv -- that
//   error was the self-occlusion a horizon bias used to hide, so there is none.
// - The radius is R on both screen axes; the background (depth past far) is open, as a sample and
//   as a pixel.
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

float4 main(v2f pixel) : SV_Target
{
    // The pixel's texel centre, where its G-buffer values hold exactly: the pass does not depend on
    // how the rasteriser interpolates scrPos (a thousandth of a pixel moved every sample along its
    // surface and the AO with it).
    float2 uv = (floor(pixel.scrPos.xy / _CameraParams.zw) + 0.5) * _CameraParams.zw;
    float depth;
    float3 normal;
    DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, uv), depth, normal);
    float3 p = ViewPosition(uv, depth);
    float3 view = ViewVector(p);
    float nv = dot(normal, view);
    // Screen UV per unit of the radius, on each axis (x is wider by the aspect ratio).
    float2 radius = (_SampleRange * (1.0 / 2048.0) / ViewScale(depth)) * float2(_CameraParams.y / _CameraParams.x, 1.0);
    float reach = _Area * (1.0 / 2048.0);                   // the radius in units of far
    float fade = STEPS / reach;                             // a sample's weight falls 1 per step past R
    float2 texels = 1.0 / _CameraParams.zw;                 // the G-buffer's size: one division per pixel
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
        float2 screen = unit;
        unit = float2(turn_c * unit.x - turn_s * unit.y, turn_s * unit.x + turn_c * unit.y);
#else
        float a = angle0 + float(d) * (TWO_PI / DIRECTIONS);
        float2 screen = float2(cos(a), sin(a));
#endif
        float2 dir = screen * radius;
        // The slice's in-plane axis D (the screen direction, at right angles to V) and the cosine,
        // from V, of where the slice leaves the tangent plane on this side.
        float3 side = float3(screen, 0.0) - view * dot(view.xy, screen);
        float nd = dot(normal, side) * rsqrt(dot(side, side));
        float tangent = -nd * rsqrt(nv * nv + nd * nd + 1e-12);
        float horizon = tangent;
        for (int s = 1; s <= STEPS; s++)
        {
            float2 suv = uv + dir * (float(s) / STEPS);
            // Read the texel at its centre: the texel whose plane is used is the one whose centre is
            // used, whichever way a sampler rounds a coordinate near a texel's edge.
            float2 cuv = (floor(suv * texels) + 0.5) * _CameraParams.zw;
            // Past the screen's edge the sampler returns the edge texel: its plane is taken where
            // that texel is (the surface continued past the edge), not at the edge's depth moved
            // off-screen, which stood a wall there and darkened the pixels along every edge.
            cuv = clamp(cuv, 0.5 * _CameraParams.zw, 1.0 - 0.5 * _CameraParams.zw);
            float4 enc = tex2D(_CameraDepthNormalsTexture, cuv);
            float sdepth = DecodeFloatRG(enc.zw);
            // The texel's normal up to scale, which the plane's cut does not need: DecodeViewNormalStereo
            // times dot(nn, nn) / 2, without its division.
            float2 st = enc.xy * (2.0 * 1.7777) - 1.7777;
            float3 snormal = float3(2.0 * st, 1.0 - dot(st, st));
            float3 centre = ViewPosition(cuv, sdepth);
            // The view ray through suv, origin + ray * t at depth t: from the eye (origin 0) through a
            // perspective, from the image plane along -z through an orthographic projection.
            float3 origin = ViewPosition(suv, 0.0);
            float3 ray = ViewPosition(suv, 1.0) - origin;
            // Along the ray, the texel's plane; kept within 2x of its depth where the plane is seen edge-on.
            float t = clamp(dot(centre - origin, snormal) / dot(ray, snormal), 0.5 * sdepth, 2.0 * sdepth);
            float3 v = origin + ray * t - p;
            float len2 = dot(v, v);
            float inv = rsqrt(len2 + 1e-12);
            float weight = saturate(STEPS + 1.0 - len2 * inv * fade) * step(sdepth, 1.0);
            horizon = max(horizon, tangent + weight * (dot(view, v) * inv - tangent));
        }
        occlusion += horizon - tangent;
    }
    // The background (depth past far) is open, as ground truth has it: no grey line along the edge of
    // a floor that reaches the far plane, where the sky's pixels saw the floor as an occluder.
    float ao = max(saturate(1.0 - occlusion / DIRECTIONS), 1.0 - step(depth, 1.0));
#if OUTPUT_DEPTH
    return float4(ao, depth, 0.0, 1.0);
#else
    return float4(ao, ao, ao, 1.0);
#endif
}
