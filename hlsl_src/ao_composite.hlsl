// The last pass of an AO effect in an engine: the (blurred) AO applied to the scene's colour, or
// shown alone. _AOParams.x is the intensity, an exponent on AO (0: no AO, 1: as computed, 2: twice
// as dark in log terms); .y the output mode: 0 AO only, 1 composited (colour x AO), 2 split (left of
// .z the colour alone, right of it composited). FLIP_Y 1 writes WebGPU's top-row-first order.
#include "fullscreen.hlsli"

#ifndef FLIP_Y
#define FLIP_Y 0
#endif
#if FLIP_Y != 0 && FLIP_Y != 1
#error FLIP_Y must be 0 or 1
#endif

sampler2D _AOTex;          // AO in r, lutao's order (row 0 = bottom)
sampler2D _ColorTex;       // the scene's colour, in the engine's own order
float4 _AOParams;          // (intensity, output mode, split position 0..1, 0)

float4 main(v2f pixel) : SV_Target
{
    float2 uv = pixel.scrPos.xy;
#if FLIP_Y
    float2 ao_uv = float2(uv.x, 1.0 - uv.y);
#else
    float2 ao_uv = uv;
#endif
    float ao = pow(saturate(tex2D(_AOTex, ao_uv).r), max(_AOParams.x, 0.0));
    float4 colour = tex2D(_ColorTex, uv);
    float4 composited = float4(colour.rgb * ao, colour.a);
    float4 only = float4(ao, ao, ao, 1.0);
    float4 split = uv.x < _AOParams.z ? colour : composited;
    return _AOParams.y < 0.5 ? only : (_AOParams.y < 1.5 ? composited : split);
}
