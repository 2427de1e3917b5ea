// Speed floor: a full-screen pass that does nothing but write a constant (the draw's fixed cost).
#include "ssao_common.hlsli"

float4 main(v2f pixel) : SV_Target
{
    return float4(pixel.scrPos.x * 0.0 + 1.0, 1.0, 1.0, 1.0);
}
