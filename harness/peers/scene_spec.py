"""A lutao scene as the JSON the engines' scene generators (web/peers.js) build it from: its camera
and its primitives, each plane a square large enough to fill the view (a plane is infinite in
lutao's ray casts; an engine needs a mesh)."""

from __future__ import annotations

import numpy as np

from ..scenes import Scene


def _plane_quad(prim: dict, eye: np.ndarray, far: float) -> dict:
    n = np.asarray(prim["normal"], float)
    p = np.asarray(prim["point"], float)
    # Centred where the camera is nearest to the plane, 4 far across: every visible point is on it.
    centre = eye - float((eye - p) @ n) * n
    helper = np.array([0.0, 1.0, 0.0]) if abs(n[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return {"type": "quad", "centre": centre.tolist(), "u": (u * 2 * far).tolist(), "v": (v * 2 * far).tolist(),
            "normal": n.tolist()}


def spec(scene: Scene, width: int, height: int) -> dict:
    cam = scene.camera
    prims = []
    for prim in scene.primitives:
        if prim["type"] == "plane":
            prims.append(_plane_quad(prim, cam.position, cam.far))
        elif prim["type"] == "sphere":
            prims.append({"type": "sphere", "centre": np.asarray(prim["center"]).tolist(), "radius": prim["radius"]})
        else:
            lo, hi = np.asarray(prim["min"], float), np.asarray(prim["max"], float)
            prims.append({"type": "box", "centre": ((lo + hi) / 2).tolist(), "size": (hi - lo).tolist()})
    return {"name": scene.name, "width": width, "height": height, "radius": scene.radius,
            "camera": {"position": cam.position.tolist(), "target": cam.target.tolist(), "fov_y": cam.fov_y,
                       "near": cam.near, "far": cam.far},
            "primitives": prims}
