// The original algorithm, paper figure 2: 16 kernel vectors reflected about a random vector from a
// tiled noise texture, flipped into the normal's hemisphere, one depth-difference test each.
#include "ssao_common.hlsli"

// NOISE_MODE 0 (paper): normalize(raw colour) -- the noise colour is never remapped to [-1,1], so
// every mirror vector lies in the positive octant. NOISE_MODE 1: remapped, then normalized.
#ifndef NOISE_MODE
#define NOISE_MODE 0
#endif
#if NOISE_MODE != 0 && NOISE_MODE != 1
#error NOISE_MODE must be 0 (the paper: raw noise colour) or 1 (remapped to [-1,1])
#endif

sampler2D _NoiseTex;
float _NoiseFactor;

ssao_real4 main(v2f pixel) : SV_Target
{
    ssao_real depth;
    ssao_real3 normal;
    DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, pixel.scrPos.xy), depth, normal);

    ssao_real occlusion = 0.0;
    for (int i = 0; i < SAMPLES; i++)
    {
#if NOISE_MODE == 0
        ssao_real3 randomvec = normalize(tex2D(_NoiseTex, pixel.scrPos.xy * _NoiseFactor).rgb);
#else
        ssao_real3 randomvec = normalize(tex2D(_NoiseTex, pixel.scrPos.xy * _NoiseFactor).rgb * 2.0 - 1.0);
#endif
        ssao_real3 ray = reflect(RAND_SAMPLES[i], randomvec);
        ssao_real fSignValue = sign(dot(ray, normal));
        ssao_real3 position = ssao_real3(pixel.scrPos.xy, depth * _ProjectionParams.z);

        ssao_real3 hemi_ray = position + (fSignValue * ray * _SampleRange / 2048.0f / depth);

        ssao_real near_depth;
        ssao_real3 near_normal;
        DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, hemi_ray.xy), near_depth, near_normal);

        ssao_real falloff = _Falloff / 2048.0f;
        ssao_real Area = _Area / 2048.0f;
        ssao_real difference = (depth - near_depth);
        ssao_real fCalcStep = step(falloff, difference);
        ssao_real fSmoothStep = smoothstep(falloff, Area, difference);
        occlusion += fCalcStep * (1.0f - fSmoothStep);
    }
    ssao_real ao = 1.0 - occlusion / SAMPLES;
    return ssao_real4(ao, ao, ao, 1.0);
}
