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


def triangles(heavy: dict) -> int:
    """The heavy scene's extra triangles: `instances` spheres of `rings` x `segments` quads, two
    triangles each (web/peers.js builds the same index arrays in both engines)."""
    return int(heavy["instances"]) * int(heavy["rings"]) * int(heavy["segments"]) * 2


def heavy(scene: Scene, width: int, height: int, cfg: dict) -> dict:
    """The time scene made heavy (peers.toml [run.heavy]): its own primitives, plus `instances` spheres
    of radius `radius` resting on its floor (y = 0) in `area` ([x0, z0, x1, z1]), outside its boxes'
    footprints, each a mesh of `rings` x `segments` quads, drawn instanced. The camera, R and the
    peers' settings are the time scene's: only the triangle count changes, so a method that renders
    the scene a second time (its own normals or depth) pays for it as a user's app would make it pay."""
    sp = spec(scene, width, height)
    rng = np.random.default_rng(int(cfg.get("seed", 7)))
    x0, z0, x1, z1 = (float(v) for v in cfg["area"])
    r = float(cfg["radius"])
    boxes = [(np.asarray(p["min"], float), np.asarray(p["max"], float)) for p in scene.primitives if p["type"] == "box"]
    at: list[list[float]] = []
    while len(at) < int(cfg["instances"]):
        x, z = float(rng.uniform(x0, x1)), float(rng.uniform(z0, z1))
        if not any(lo[0] - r <= x <= hi[0] + r and lo[2] - r <= z <= hi[2] + r for lo, hi in boxes):
            at.append([x, r, z])
    sp["primitives"] = sp["primitives"] + [{"type": "instances", "radius": r, "rings": int(cfg["rings"]),
                                            "segments": int(cfg["segments"]), "at": at}]
    sp["name"] = f"{scene.name} (heavy)"
    sp["triangles"] = triangles(cfg)
    return sp
