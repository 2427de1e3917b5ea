// Shared declarations of the SSAO passes: the precision knob, the sample kernel, the G-buffer codec
// (depthnormals.hlsli) and the uniforms every pass reads.
#ifndef SSAO_COMMON_HLSLI
#define SSAO_COMMON_HLSLI

// `ssao_real` is the precision knob of every variant: `float` (highp) or `min16float`, which glslang
// decorates RelaxedPrecision and SPIRV-Cross writes as `mediump` -- what Mali-400 fragment shaders
// get, since they have no highp.
#ifndef PRECISION_MEDIUMP
#define PRECISION_MEDIUMP 0
#endif
#if PRECISION_MEDIUMP != 0 && PRECISION_MEDIUMP != 1
#error PRECISION_MEDIUMP must be 0 or 1
#endif
#if PRECISION_MEDIUMP
#define ssao_real min16float
#define ssao_real2 min16float2
#define ssao_real3 min16float3
#define ssao_real4 min16float4
#else
#define ssao_real float
#define ssao_real2 float2
#define ssao_real3 float3
#define ssao_real4 float4
#endif

#ifndef SAMPLES
#define SAMPLES 16
#endif

#include "kernels.hlsli"

#include "fullscreen.hlsli"
#include "depthnormals.hlsli"

sampler2D _CameraDepthNormalsTexture;
#ifndef UNITY_CG_INCLUDED
float4 _ProjectionParams;     // inside Unity, UnityShaderVariables.cginc declares and sets it
#endif
float _SampleRange;
float _Falloff;
float _Area;

#endif
