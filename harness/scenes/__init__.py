"""Minimal analytic scenes: planes, spheres, axis-aligned boxes and a camera, one TOML file each.

Depth, normals and ground-truth ambient occlusion all come from exact ray casts against the same
primitives (scene.py); there is no mesh, no engine and no rasteriser of our own.
"""

from .scene import (
    Camera,
    GBuffer,
    GroundTruth,
    Scene,
    camera_params,
    encode_depth_normals,
    gbuffer,
    ground_truth,
    ground_truth_at,
    list_scenes,
    load,
    shader_params,
)

__all__ = [
    "Camera",
    "GBuffer",
    "GroundTruth",
    "Scene",
    "camera_params",
    "encode_depth_normals",
    "gbuffer",
    "ground_truth",
    "ground_truth_at",
    "list_scenes",
    "load",
    "shader_params",
]
