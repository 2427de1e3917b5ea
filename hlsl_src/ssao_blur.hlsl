// The pass an SSAO pipeline runs next: a depth-aware (bilateral) box blur of BLUR_SIZE x BLUR_SIZE
// texels, which averages away the noise tile's pattern while keeping depth edges. `tile16` blurs
// over the whole 16x16 noise tile: the blur lutao judges a LUT against the original after
// (harness/stages/score.py models it tap for tap).
#include "ssao_common.hlsli"

#ifndef BLUR_SIZE
#define BLUR_SIZE 4
#endif
#if BLUR_SIZE < 1 || BLUR_SIZE > 32
#error BLUR_SIZE must be 1..32
#endif
// A tap counts fully when its depth lies within a few percent of the centre's (a surface, even a
// slanted one), and hardly at all across a depth edge: w = 1 / (1 + (dd / (BLUR_SIGMA * depth))^2).
#define BLUR_SIGMA 0.02

sampler2D _AOTex;          // AO at the same resolution (in r)
float4 _AOTexelSize;

float4 main(v2f pixel) : SV_Target
{
    float depth = DecodeFloatRG(tex2D(_CameraDepthNormalsTexture, pixel.scrPos.xy).zw);
    float sum = 0.0;
    float wsum = 0.0;
    for (int j = -(BLUR_SIZE / 2); j < BLUR_SIZE - BLUR_SIZE / 2; j++)
    {
        for (int i = -(BLUR_SIZE / 2); i < BLUR_SIZE - BLUR_SIZE / 2; i++)
        {
            // Whole-texel offsets from the pixel centre: every tap is a texel centre.
            float2 uv = pixel.scrPos.xy + float2(i, j) * _AOTexelSize.xy;
            float d = DecodeFloatRG(tex2D(_CameraDepthNormalsTexture, uv).zw);
            float rel = (depth - d) / (BLUR_SIGMA * depth);
            float w = 1.0 / (1.0 + rel * rel);
            sum += tex2D(_AOTex, uv).r * w;
            wsum += w;
        }
    }
    float ao = sum / wsum;
    return float4(ao, ao, ao, 1.0);
}
