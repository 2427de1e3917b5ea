// A tonemap written as engines write post-processing (not lutao's): its own entry point, a separate
// texture and sampler, a named constant buffer, a float define, an include without a space and a
// loop over a uniform count (which GLSL ES 1.00's Appendix A cannot express).
#include"tonemap_common.h"
#ifndef EXPOSURE_BIAS
#define EXPOSURE_BIAS 0.0
#endif
Texture2D<float4> SceneColor : register(t0);
SamplerState LinearClamp : register(s0);
cbuffer TonemapParams : register(b0) { float Exposure; float WhitePoint; int TapCount; float2 TexelSize; };
struct VSOut { float4 pos : SV_Position; float2 uv : TEXCOORD0; };
float4 PSMain(VSOut i) : SV_Target
{
    float3 c = 0;
    for (int k = 0; k < TapCount; k++)
        c += SceneColor.Sample(LinearClamp, i.uv + float2(k, 0) * TexelSize).rgb;
    c /= max(TapCount, 1);
    c *= exp2(Exposure + EXPOSURE_BIAS);
    return float4(ACESFilm(c) / ACESFilm(WhitePoint.xxx), 1);
}
