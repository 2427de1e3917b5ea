// Beyond the paper: fewer samples, then a depth-aware (bilateral) 4x4 blur, which averages away the
// 4x4 noise pattern of an interleaved kernel while keeping depth edges.
#include "ssao_common.hlsli"

sampler2D _AOTex;          // full-resolution noisy AO (in r)
float4 _AOTexelSize;

float4 main(v2f pixel) : SV_Target
{
    float depth;
    float3 normal;
    DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, pixel.scrPos.xy), depth, normal);
    float sum = 0.0;
    float wsum = 0.0;
    for (int j = -2; j < 2; j++)
    {
        for (int i = -2; i < 2; i++)
        {
            float2 uv = pixel.scrPos.xy + (float2(i, j) + 0.5) * _AOTexelSize.xy;
            float d;
            float3 n;
            DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, uv), d, n);
            float w = 1.0 / (abs(depth - d) * 1000.0 + 0.001);
            sum += tex2D(_AOTex, uv).r * w;
            wsum += w;
        }
    }
    float ao = sum / wsum;
    return float4(ao, ao, ao, 1.0);
}
