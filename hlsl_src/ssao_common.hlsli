// Shared declarations of the SSAO passes: UnityCG's depth-normals codec and the sample kernel.
// Written to match UnityCG.cginc (EncodeFloatRG, DecodeFloatRG, EncodeViewNormalStereo,
// DecodeViewNormalStereo, DecodeDepthNormal) so that a G-buffer baked by the harness decodes as
// Unity's _CameraDepthNormalsTexture does.
#ifndef SSAO_COMMON_HLSLI
#define SSAO_COMMON_HLSLI

// `real` is the precision knob of every variant: `float` (highp) or `min16float`, which glslang
// decorates RelaxedPrecision and SPIRV-Cross writes as `mediump` -- what Mali-400 fragment shaders
// get, since they have no highp.
#ifndef PRECISION_MEDIUMP
#define PRECISION_MEDIUMP 0
#endif
#if PRECISION_MEDIUMP
#define real min16float
#define real2 min16float2
#define real3 min16float3
#define real4 min16float4
#else
#define real float
#define real2 float2
#define real3 float3
#define real4 float4
#endif

#ifndef SAMPLES
#define SAMPLES 16
#endif

#include "kernels.hlsli"

// Interpolated full-screen UV (Unity's `scrPos` of an image effect), written by fullscreen.hlsl.
struct v2f
{
    float4 pos : SV_POSITION;
    float2 scrPos : TEXCOORD0;
};

real2 EncodeFloatRG(real v)
{
    real2 kEncodeMul = real2(1.0, 255.0);
    real kEncodeBit = 1.0 / 255.0;
    real2 enc = kEncodeMul * v;
    enc = frac(enc);
    enc.x -= enc.y * kEncodeBit;
    return enc;
}

real DecodeFloatRG(real2 enc)
{
    real2 kDecodeDot = real2(1.0, 1.0 / 255.0);
    return dot(enc, kDecodeDot);
}

real2 EncodeViewNormalStereo(real3 n)
{
    real kScale = 1.7777;
    real2 enc = n.xy / (n.z + 1.0);
    enc /= kScale;
    enc = enc * 0.5 + 0.5;
    return enc;
}

real3 DecodeViewNormalStereo(real4 enc4)
{
    real kScale = 1.7777;
    real3 nn = enc4.xyz * real3(2.0 * kScale, 2.0 * kScale, 0.0) + real3(-kScale, -kScale, 1.0);
    real g = 2.0 / dot(nn.xyz, nn.xyz);
    real3 n;
    n.xy = g * nn.xy;
    n.z = g - 1.0;
    return n;
}

void DecodeDepthNormal(real4 enc, out real depth, out real3 normal)
{
    depth = DecodeFloatRG(enc.zw);
    normal = DecodeViewNormalStereo(enc);
}

sampler2D _CameraDepthNormalsTexture;
float4 _ProjectionParams;
float _SampleRange;
float _Falloff;
float _Area;

#endif
