// The original algorithm, paper figure 2: 16 kernel vectors reflected about a random vector from a
// tiled noise texture, flipped into the normal's hemisphere, one depth-difference test each.
#include "ssao_common.hlsli"

// NOISE_MODE 0 (paper): normalize(raw colour) -- the noise colour is never remapped to [-1,1], so
// every mirror vector lies in the positive octant. NOISE_MODE 1: remapped, then normalized.
#ifndef NOISE_MODE
#define NOISE_MODE 0
#endif

sampler2D _NoiseTex;
float _NoiseFactor;

real4 main(v2f pixel) : SV_Target
{
    real depth;
    real3 normal;
    DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, pixel.scrPos.xy), depth, normal);

    real occlusion = 0.0;
    for (int i = 0; i < SAMPLES; i++)
    {
#if NOISE_MODE == 0
        real3 randomvec = normalize(tex2D(_NoiseTex, pixel.scrPos.xy * _NoiseFactor).rgb);
#else
        real3 randomvec = normalize(tex2D(_NoiseTex, pixel.scrPos.xy * _NoiseFactor).rgb * 2.0 - 1.0);
#endif
        real3 ray = reflect(RAND_SAMPLES[i], randomvec);
        real fSignValue = sign(dot(ray, normal));
        real3 position = real3(pixel.scrPos.xy, depth * _ProjectionParams.z);

        real3 hemi_ray = position + (fSignValue * ray * _SampleRange / 2048.0f / depth);

        real near_depth;
        real3 near_normal;
        DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, hemi_ray.xy), near_depth, near_normal);

        real falloff = _Falloff / 2048.0f;
        real Area = _Area / 2048.0f;
        real difference = (depth - near_depth);
        real fCalcStep = step(falloff, difference);
        real fSmoothStep = smoothstep(falloff, Area, difference);
        occlusion += fCalcStep * (1.0f - fSmoothStep);
    }
    real ao = 1.0 - occlusion / SAMPLES;
    return real4(ao, ao, ao, 1.0);
}
