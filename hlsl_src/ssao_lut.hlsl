// The paper's technique, figure 6: the reflected kernel vector is fetched from a baked lookup
// texture (lutgen) instead of computed. The LUT is SAMPLES tiles of 16x16 texels side by side.
#include "ssao_common.hlsli"

// LUT_ADDRESSING 0 (paper): one 16x16 tile stretched over the whole screen (scrPos.x*16/256), so
// the noise pattern is not the original's. LUT_ADDRESSING 1: the tile repeats _NoiseFactor times
// across the screen, the same noise texel the original reads.
#ifndef LUT_ADDRESSING
#define LUT_ADDRESSING 0
#endif
#if LUT_ADDRESSING != 0 && LUT_ADDRESSING != 1
#error LUT_ADDRESSING must be 0 (the paper: one tile over the screen) or 1 (tiled like the noise)
#endif
// SIGN_DECODE 0 (paper): |ray| in RGB and a sign code in alpha. 1: RGB = ray * 0.5 + 0.5 (any
// UNORM format, alpha unused). 2: RGB = ray itself (signed: float or SNORM storage).
#ifndef SIGN_DECODE
#define SIGN_DECODE 0
#endif
#if SIGN_DECODE < 0 || SIGN_DECODE > 2
#error SIGN_DECODE must be 0 (the paper: sign code in alpha), 1 (x * 0.5 + 0.5) or 2 (signed storage)
#endif

// The paper's tile is 16x16 (one tile per kernel vector, a 16x16 noise texture); NOISE_SIZE
// generalises it, and the LUT is then NOISE_SIZE * SAMPLES texels wide, NOISE_SIZE high.
#ifndef NOISE_SIZE
#define NOISE_SIZE 16
#endif
#if NOISE_SIZE < 1 || NOISE_SIZE > 256
#error NOISE_SIZE must be 1..256 texels
#endif
#define TILE ((float)NOISE_SIZE)
#define LUT_WIDTH (TILE * SAMPLES)

sampler2D _SampleTex;
float _NoiseFactor;

ssao_real4 main(v2f pixel) : SV_Target
{
    ssao_real depth;
    ssao_real3 normal;
    DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, pixel.scrPos.xy), depth, normal);

    ssao_real3 position = ssao_real3(pixel.scrPos.xy, depth * _ProjectionParams.z);
    ssao_real radius_depth = _SampleRange / 2048.0f / depth;
    ssao_real falloff = _Falloff / 2048.0f;
    ssao_real Area = _Area / 2048.0f;

    ssao_real occlusion = 0.0;
    for (int i = 0; i < SAMPLES; i++)
    {
#if LUT_ADDRESSING == 0
        // With SAMPLES == 16 and NOISE_SIZE == 16 this is the paper's i*16/256 + scrPos.x*16/256
        // (the paper writes `Float2`, which Cg does not have).
        float2 lut_uv = float2((i * TILE / LUT_WIDTH) + (pixel.scrPos.x * TILE / LUT_WIDTH), pixel.scrPos.y);
#else
        float2 tile_uv = pixel.scrPos.xy * _NoiseFactor;
        float2 lut_uv = float2((i * TILE / LUT_WIDTH) + (frac(tile_uv.x) * TILE / LUT_WIDTH), tile_uv.y);
#endif
        ssao_real4 texray = tex2D(_SampleTex, lut_uv);

#if SIGN_DECODE == 0
        int iRayAlpha = texray.a * 256.0f;
        texray.x *= iRayAlpha / 2 == 2 || iRayAlpha / 2 == 3 ? -1 : 1;
        texray.y *= iRayAlpha / 2 == 1 || iRayAlpha / 2 == 3 ? -1 : 1;
        texray.z *= iRayAlpha % 2 == 1 ? -1 : 1;
#elif SIGN_DECODE == 1
        texray.xyz = texray.xyz * 2.0 - 1.0;
#endif

        ssao_real fSign = sign(dot(texray.xyz, normal));
        ssao_real3 hemi_ray = position + fSign * texray.xyz * radius_depth;

        ssao_real occ_depth;
        ssao_real3 occ_normal;
        DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, hemi_ray.xy), occ_depth, occ_normal);

        ssao_real difference = (depth - occ_depth);
        ssao_real fCalcStep = step(falloff, difference);
        ssao_real fSmoothStep = smoothstep(falloff, Area, difference);
        occlusion += fCalcStep * (1.0f - fSmoothStep);
    }
    ssao_real ao = 1.0 - occlusion / SAMPLES;
    return ssao_real4(ao, ao, ao, 1.0);
}
