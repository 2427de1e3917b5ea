"""`lutao scenes export`: every scene's inputs as files, so an engine can be judged on lutao's scenes.

Per scene and resolution, top row first like every image file (texture row 0, v = 0, is the file's
last row): the DepthNormals texture as the shaders sample it (RGBA8 PNG, alpha unassociated), linear
depth and view-space normals as float EXR, and a JSON with the camera and the shader's parameters.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from ..errors import LutaoError, writing
from ..files import atomic_path, atomic_write, check_png_complete
from .scene import Scene, gbuffer, shader_params

NOTES = {
    "row_order": "every file is stored top row first: texture row 0 (v = 0, Unity's GetPixel(x, 0)) is the last row",
    "depthnormals": "Unity's _CameraDepthNormalsTexture: RG = view normal, stereographic (EncodeViewNormalStereo, "
                    "scale 1.7777); BA = linear depth 0..1 of far (EncodeFloatRG); alpha is data, never premultiply. OpenImageIO "
                    "premultiplies a PNG with alpha when it reads it: open it with the hint oiio:UnassociatedAlpha = 1 "
                    "(ImageSpec.attribute), or the depth in BA is corrupted (0.17 mean, 0.70 max)",
    "depth": "linear depth, 0..1 of the far plane; 1 where nothing is hit",
    "normals": "view-space unit normals, Unity convention (+z towards the camera, the camera looks down -z)",
    "shader_params": "the paper's uniforms for this scene: _SampleRange, _Area, _Falloff are 2048 x the screen "
                     "or depth fraction; _NoiseFactor = width / noise size; _ProjectionParams = (1, near, far, 1/far)",
}


def write_image(path: Path, pixels: np.ndarray, dtype: str) -> None:
    """Write (H, W, C) pixels, given row 0 = bottom, as a top-down file."""
    a = np.ascontiguousarray(pixels[::-1])
    h, w, c = a.shape
    spec = oiio.ImageSpec(w, h, c, dtype)
    spec.attribute("oiio:UnassociatedAlpha", 1)
    spec.attribute("oiio:ColorSpace", "Raw" if dtype == "uint8" else "Linear")
    with atomic_path(path) as tmp:
        out = oiio.ImageOutput.create(str(tmp))
        if out is None or not out.open(str(tmp), spec) or not out.write_image(a) or not out.close():
            raise LutaoError(f"{path}: OpenImageIO could not write it: {oiio.geterror() or 'unknown error'}")
        if path.suffix.lower() == ".png":
            check_png_complete(tmp, path)


def export(scene: Scene, width: int, height: int, out: Path) -> list[Path]:
    """The scene's inputs at width x height into `out`; returns the files written."""
    gb = gbuffer(scene, width, height)
    stem = out / f"{scene.name}_{width}x{height}"
    files = [stem.with_suffix(".depthnormals.png"), stem.with_suffix(".depth.exr"), stem.with_suffix(".normals.exr"),
             stem.with_suffix(".json")]
    cam = scene.camera
    meta = {"scene": scene.name, "doc": scene.doc, "resolution": [width, height],
            "camera": {"position": cam.position.tolist(), "target": cam.target.tolist(), "fov_y": cam.fov_y,
                       "near": cam.near, "far": cam.far},
            "ssao_radius": scene.radius, "shader_params": shader_params(scene, width, height),
            "files": [f.name for f in files[:3]], "notes": NOTES}
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
        write_image(files[0], gb.encoded, "uint8")
        write_image(files[1], gb.depth.astype(np.float32)[..., None], "float")
        write_image(files[2], gb.normal_view.astype(np.float32), "float")
        atomic_write(files[3], json.dumps(meta, indent=1) + "\n")
    return files
