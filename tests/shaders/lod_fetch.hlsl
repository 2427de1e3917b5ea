// An explicit-LOD fetch (as FXAA-style shaders do): GLSL ES 1.00 needs GL_EXT_shader_texture_lod for it.
Texture2D Source;
SamplerState PointClamp;
cbuffer Params { float2 Offset; float Lod; };
float4 Main(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return Source.SampleLevel(PointClamp, uv + Offset, Lod);
}
