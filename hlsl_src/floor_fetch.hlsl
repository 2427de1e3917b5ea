// Speed floor: the same number and pattern of texture fetches as an SSAO variant, and no more
// arithmetic than the addressing needs, so each variant's time is a ratio to its fetch-bound limit.
// FETCH_PATTERN 0: the original's (the noise fetch inside the loop, as the paper writes it and as
// SPIR-V keeps it, then one dependent G-buffer fetch per sample); 1: the LUT's (one LUT fetch and
// one dependent G-buffer fetch per sample); 2: the horizon method's (one noise fetch, then
// SAMPLES dependent G-buffer fetches: hbao's directions x steps); 3: one G-buffer fetch, written out
// (a point-sampled copy: drawn at half resolution, the depth downsample a half-resolution AO pass needs).
#include "ssao_common.hlsli"

#ifndef FETCH_PATTERN
#define FETCH_PATTERN 1
#endif
#if FETCH_PATTERN < 0 || FETCH_PATTERN > 3
#error FETCH_PATTERN must be 0..3
#endif

// How many dependent G-buffer fetches: SAMPLES, or FETCHES where hbao's directions x steps is not
// one of the kernels' sample counts (3 x 2: hbao.d3s2).
#ifndef FETCHES
#define FETCHES -1
#endif
#if FETCHES < 0
#define FETCH_COUNT SAMPLES
#else
#define FETCH_COUNT FETCHES
#endif

sampler2D _NoiseTex;
sampler2D _SampleTex;
float _NoiseFactor;

float4 main(v2f pixel) : SV_Target
{
    float4 centre = tex2D(_CameraDepthNormalsTexture, pixel.scrPos.xy);
#if FETCH_PATTERN == 3
    return centre;
#else
    float acc = centre.z;
#if FETCH_PATTERN == 2
    float2 dir = tex2D(_NoiseTex, pixel.scrPos.xy * _NoiseFactor).xy * 0.001;
#endif
    for (int i = 0; i < FETCH_COUNT; i++)
    {
#if FETCH_PATTERN == 2
        float2 off = dir * (i + 1);
#elif FETCH_PATTERN == 0
        float2 off = tex2D(_NoiseTex, pixel.scrPos.xy * _NoiseFactor).xy * (i + 1) * 0.001;
#else
        float2 off = tex2D(_SampleTex, float2((i * 16.0f + pixel.scrPos.x * 16.0f) / (16.0f * SAMPLES), pixel.scrPos.y)).xy * 0.01;
#endif
        acc += tex2D(_CameraDepthNormalsTexture, pixel.scrPos.xy + off).z;
    }
    return float4(acc / (FETCH_COUNT + 1), 0.0, 0.0, 1.0);
#endif
}
