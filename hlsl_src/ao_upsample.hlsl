// Beyond the paper: half-resolution AO back to full resolution with one bilinear fetch where that is
// safe. The AO pass writes (AO, linear depth) (hbao.hlsl OUTPUT_DEPTH); where the filtered depth
// agrees with the pixel's own to UPSAMPLE_TOLERANCE, the filtered AO is used as it is (one G-buffer
// and one AO fetch); only across a depth edge are the four nearest texels weighted by how well their
// depths agree. Those four are read at their centres, where bilinear filtering returns the texel.
#include "ssao_common.hlsli"

sampler2D _AOTex;          // (AO, depth) at half resolution, filtered LINEAR
float4 _AOTexelSize;       // (1/w, 1/h, w, h) of _AOTex, as Unity's _TexelSize

// EXPLICIT_LOD 1: the edge taps sample at level 0 explicitly, as WGSL requires of a sample inside
// non-uniform control flow; GLSL ES 1.00 has no explicit level in fragment shaders without an
// extension, and needs none here (no mips: the level cannot change what is read).
#ifndef EXPLICIT_LOD
#define EXPLICIT_LOD 1
#endif
#if EXPLICIT_LOD != 0 && EXPLICIT_LOD != 1
#error EXPLICIT_LOD must be 0 or 1
#endif

// EDGE_AWARE 0: bilinear AO everywhere, no G-buffer fetch -- for renderers that run both sides of
// a branch (llvmpipe and lavapipe mask lanes and never skip code, so the edge taps cost always).
#ifndef EDGE_AWARE
#define EDGE_AWARE 1
#endif
#if EDGE_AWARE != 0 && EDGE_AWARE != 1
#error EDGE_AWARE must be 0 or 1
#endif

// Relative depth difference below which bilinear AO is trusted: the blur's BLUR_SIGMA (score.py).
#define UPSAMPLE_TOLERANCE 0.02

float4 main(v2f pixel) : SV_Target
{
    float2 uv = pixel.scrPos.xy;
    float4 c = tex2D(_AOTex, uv);
    float ao = c.r;
#if EDGE_AWARE
    float depth = DecodeFloatRG(tex2D(_CameraDepthNormalsTexture, uv).zw);
    if (abs(c.g - depth) > UPSAMPLE_TOLERANCE * depth)
    {
        float2 base = (floor(uv * _AOTexelSize.zw - 0.5) + 0.5) * _AOTexelSize.xy;
        float sum = 0.0;
        float wsum = 0.0;
        for (int j = 0; j < 2; j++)
        {
            for (int i = 0; i < 2; i++)
            {
                float2 tuv = base + float2(i, j) * _AOTexelSize.xy;
#if EXPLICIT_LOD
                float4 t = tex2Dlod(_AOTex, float4(tuv, 0.0, 0.0));
#else
                float4 t = tex2D(_AOTex, tuv);
#endif
                float rel = (t.g - depth) / (UPSAMPLE_TOLERANCE * depth);
                float w = 1.0 / (1.0 + rel * rel);
                sum += t.r * w;
                wsum += w;
            }
        }
        ao = sum / wsum;
    }
#endif
    return float4(ao, ao, ao, 1.0);
}
