// Beyond the paper: AO computed at half resolution, brought back to full resolution by a
// depth-aware (joint bilateral) upsample of the four nearest low-resolution texels.
#include "ssao_common.hlsli"

sampler2D _AOTex;          // half-resolution AO (in r)
float4 _AOTexelSize;       // (1/w, 1/h, w, h) of _AOTex, as Unity's _TexelSize

float4 main(v2f pixel) : SV_Target
{
    float depth;
    float3 normal;
    DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, pixel.scrPos.xy), depth, normal);
    float2 base = (floor(pixel.scrPos.xy * _AOTexelSize.zw - 0.5) + 0.5) * _AOTexelSize.xy;
    float sum = 0.0;
    float wsum = 0.0;
    for (int j = 0; j < 2; j++)
    {
        for (int i = 0; i < 2; i++)
        {
            float2 uv = base + float2(i, j) * _AOTexelSize.xy;
            float d;
            float3 n;
            // A tap's centre lies on the edge between two G-buffer texels at 2x, so which one a
            // NEAREST fetch returns would be float32's rounding of uv (fused multiply-add or not);
            // a quarter of a G-buffer texel further (an eighth of this texel) makes it the one at
            // the larger u and v on every compiler.
            DecodeDepthNormal(tex2D(_CameraDepthNormalsTexture, uv + 0.125 * _AOTexelSize.xy), d, n);
            float2 f = abs(pixel.scrPos.xy - uv) * _AOTexelSize.zw;
            float w = (1.0 - f.x) * (1.0 - f.y) / (abs(depth - d) * 1000.0 + 0.001);
            sum += tex2D(_AOTex, uv).r * w;
            wsum += w;
        }
    }
    float ao = sum / wsum;
    return float4(ao, ao, ao, 1.0);
}
