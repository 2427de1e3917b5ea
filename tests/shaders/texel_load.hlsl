// Texel fetches by pixel position (Texture2D.Load: no sampler at all), as a copy or a resolve pass
// does; SPIRV-Cross pairs the image with a dummy sampler of its own.
Texture2D<float4> Src;
float4 CopyPS(float4 pos : SV_Position) : SV_Target
{
    int2 p = int2(pos.xy);
    return Src.Load(int3(p, 0)) * 0.5 + Src.Load(int3(max(p - 1, 0), 0)) * 0.5;
}
