"""HLSL/Cg -> SPIR-V -> GLSL ES 1.00 / GLSL ES 3.00 / WGSL, one module per pipeline stage.

front (glslang) -> spirv (spirv-opt + lutao's own SPIR-V passes) -> back/* (one generator per
output format) -> validate (independent validators) -> build (cache, parallelism, atomic writes).
"""
