// A bloom upsample of someone else's style: two textures read through one sampler, globals outside
// any cbuffer, a bool define, an entry point called FragUpsample.
#ifndef HIGH_QUALITY
#define HIGH_QUALITY 0
#endif
Texture2D SceneColor;
Texture2D BloomLow;
SamplerState BilinearClamp;
float4 TexelSize;           // (1/w, 1/h, w, h) of BloomLow
float Intensity;
struct V2F { float4 pos : SV_Position; float2 uv : TEXCOORD0; };
float4 FragUpsample(V2F i) : SV_Target
{
    float3 bloom = BloomLow.Sample(BilinearClamp, i.uv).rgb;
#if HIGH_QUALITY
    bloom += BloomLow.Sample(BilinearClamp, i.uv + TexelSize.xy).rgb;
    bloom += BloomLow.Sample(BilinearClamp, i.uv - TexelSize.xy).rgb;
    bloom *= 1.0 / 3.0;
#endif
    return float4(SceneColor.Sample(BilinearClamp, i.uv).rgb + bloom * Intensity, 1.0);
}
