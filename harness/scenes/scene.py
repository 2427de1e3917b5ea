"""Scene data, exact ray casts, Unity's depth-normals encoding and Monte-Carlo ground truth."""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import tomlfile
from ..errors import LutaoError

SCENE_DIR = Path(__file__).parent
DEFAULT_RAYS = 2500   # binomial standard error <= 0.5 / sqrt(2500) = 0.01 for any pixel


@dataclass(frozen=True)
class Camera:
    position: np.ndarray
    target: np.ndarray
    fov_y: float        # degrees, vertical
    near: float
    far: float

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """right, up, back (Unity view space: the camera looks down -z)."""
        fwd = self.target - self.position
        fwd = fwd / np.linalg.norm(fwd)
        right = np.cross(fwd, [0.0, 1.0, 0.0])
        right = right / np.linalg.norm(right)
        up = np.cross(right, fwd)
        return right, up, -fwd


@dataclass(frozen=True)
class Scene:
    name: str
    doc: str
    camera: Camera
    primitives: tuple[dict, ...]
    radius: float           # the AO distance limit, world units
    source: str             # the TOML text: part of every cache key

    @property
    def digest(self) -> str:
        return hashlib.sha256(self.source.encode()).hexdigest()[:16]


def list_scenes() -> list[str]:
    return sorted(p.stem for p in SCENE_DIR.glob("*.toml"))


def _vec(d: dict, key: str, where: str) -> np.ndarray:
    v = np.asarray(d.get(key), dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise LutaoError(f"{where}: `{key}` must be three numbers")
    return v


def _primitive(prim: dict, where: str) -> dict:
    kind = prim.get("type")
    if kind == "plane":
        n = _vec(prim, "normal", where)
        if np.linalg.norm(n) < 1e-9:
            raise LutaoError(f"{where}: a plane's `normal` must not be the zero vector")
        return {"type": "plane", "point": _vec(prim, "point", where), "normal": n / np.linalg.norm(n)}
    if kind == "sphere":
        r = float(prim["radius"])
        if not (0 < r < np.inf):
            raise LutaoError(f"{where}: a sphere's `radius` must be a finite number > 0, got {prim['radius']}")
        return {"type": "sphere", "center": _vec(prim, "center", where), "radius": r}
    if kind == "box":
        lo, hi = _vec(prim, "min", where), _vec(prim, "max", where)
        if np.any(hi <= lo):
            raise LutaoError(f"{where}: box min must be below max on every axis")
        return {"type": "box", "min": lo, "max": hi}
    raise LutaoError(f"{where}: unknown primitive type {kind!r}; valid: plane, sphere, box")


def _check_camera(cam: Camera, where: str) -> None:
    if not (0 < cam.fov_y < 180):
        raise LutaoError(f"{where}: camera fov_y must lie in (0, 180) degrees, got {cam.fov_y}")
    if not (0 < cam.near < cam.far < np.inf):
        raise LutaoError(f"{where}: camera needs 0 < near < far, got near {cam.near}, far {cam.far}")
    fwd = cam.target - cam.position
    if np.linalg.norm(fwd) < 1e-9:
        raise LutaoError(f"{where}: camera position and target are the same point")
    if np.linalg.norm(np.cross(fwd / np.linalg.norm(fwd), [0.0, 1.0, 0.0])) < 1e-6:
        raise LutaoError(f"{where}: the camera looks straight up or down; its up vector (+y) is undefined")


def _check_placement(cam: Camera, prims: list[dict], where: str) -> None:
    """The camera must see the primitives from outside, not from inside a solid or on a plane."""
    pos = cam.position
    for i, prim in enumerate(prims):
        if prim["type"] == "sphere" and np.linalg.norm(pos - prim["center"]) <= prim["radius"]:
            raise LutaoError(f"{where} primitive {i}: the camera is inside this sphere")
        if prim["type"] == "box" and np.all(pos > prim["min"]) and np.all(pos < prim["max"]):
            raise LutaoError(f"{where} primitive {i}: the camera is inside this box")
        if prim["type"] == "plane" and abs(float((pos - prim["point"]) @ prim["normal"])) < cam.near:
            raise LutaoError(f"{where} primitive {i}: the camera is on this plane (closer than near)")


def load(name_or_path: str | Path) -> Scene:
    p = Path(name_or_path)
    if not p.suffix:
        p = SCENE_DIR / f"{name_or_path}.toml"
    if not p.is_file():
        raise LutaoError(f"unknown scene {name_or_path!r}; scenes: {', '.join(list_scenes())}")
    text = p.read_text()
    try:
        d = tomlfile.check(tomllib.loads(text), "scene", p)
        c = d["camera"]
        cam = Camera(_vec(c, "position", str(p)), _vec(c, "target", str(p)), float(c["fov_y"]),
                     float(c["near"]), float(c["far"]))
        prims = [_primitive(prim, f"{p} primitive {i}") for i, prim in enumerate(d.get("primitive", []))]
        radius = float(d["ssao"]["radius"])
    except (KeyError, TypeError, ValueError, tomllib.TOMLDecodeError) as e:
        raise LutaoError(f"{p}: malformed scene file ({type(e).__name__}: {e})") from None
    _check_camera(cam, str(p))
    _check_placement(cam, prims, str(p))
    if not (0 < radius < cam.far):
        raise LutaoError(f"{p}: [ssao] radius must lie in (0, far = {cam.far}), got {radius}")
    return Scene(p.stem, d.get("doc", ""), cam, tuple(prims), radius, text)


# --- ray casting --------------------------------------------------------------------------------

def intersect(scene: Scene, o: np.ndarray, d: np.ndarray, tmin: float = 1e-6,
              tmax: float | np.ndarray = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Nearest hit along each ray (o, d: (N, 3)): distance (inf on a miss) and world normal."""
    n = len(o)
    best = np.full(n, np.inf)
    normal = np.zeros((n, 3))
    limit = np.broadcast_to(np.asarray(tmax, dtype=np.float64), (n,))
    for prim in scene.primitives:
        if prim["type"] == "plane":
            pn = prim["normal"]
            denom = d @ pn
            with np.errstate(divide="ignore", invalid="ignore"):
                t = ((prim["point"] - o) @ pn) / denom
            t = np.where(np.abs(denom) > 1e-12, t, np.inf)
            nrm = np.broadcast_to(pn, (n, 3))
        elif prim["type"] == "sphere":
            oc = o - prim["center"]
            b = np.einsum("ij,ij->i", oc, d)
            c = np.einsum("ij,ij->i", oc, oc) - prim["radius"] ** 2
            disc = b * b - c
            sq = np.sqrt(np.maximum(disc, 0.0))
            t0, t1 = -b - sq, -b + sq
            t = np.where(t0 > tmin, t0, t1)
            t = np.where(disc >= 0, t, np.inf)
            nrm = (o + d * np.where(np.isfinite(t), t, 0.0)[:, None] - prim["center"]) / prim["radius"]
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = 1.0 / d
                t1 = (prim["min"] - o) * inv
                t2 = (prim["max"] - o) * inv
            t1 = np.nan_to_num(t1, nan=-np.inf)
            t2 = np.nan_to_num(t2, nan=np.inf)
            tlo, thi = np.minimum(t1, t2), np.maximum(t1, t2)
            tnear, tfar = tlo.max(axis=1), thi.min(axis=1)
            inside = tnear <= tmin
            t = np.where(inside, tfar, tnear)
            t = np.where((tnear <= tfar) & (tfar > tmin), t, np.inf)
            ax = np.where(inside, np.argmin(thi, axis=1), np.argmax(tlo, axis=1))
            nrm = np.zeros((n, 3))
            sgn = np.where(inside, 1.0, -1.0) * np.sign(d[np.arange(n), ax])
            nrm[np.arange(n), ax] = sgn
        hit = (t > tmin) & (t < best) & (t <= limit)
        best = np.where(hit, t, best)
        normal = np.where(hit[:, None], nrm, normal)
    return best, normal


@dataclass
class GBuffer:
    depth: np.ndarray         # (H, W) linear depth, 0..1 of far; 1 where nothing is hit
    normal_view: np.ndarray   # (H, W, 3) view-space normal (Unity: +z towards the camera)
    mask: np.ndarray          # (H, W) bool, geometry hit
    position: np.ndarray      # (H, W, 3) world-space hit point
    normal_world: np.ndarray  # (H, W, 3)
    encoded: np.ndarray       # (H, W, 4) uint8: _CameraDepthNormalsTexture as stored


def camera_rays(cam: Camera, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit world directions through pixel centres (row 0 = bottom) and their view-space z."""
    right, up, back = cam.basis()
    ty = np.tan(np.radians(cam.fov_y) / 2)
    tx = ty * width / height
    x = ((np.arange(width) + 0.5) / width * 2 - 1) * tx
    y = ((np.arange(height) + 0.5) / height * 2 - 1) * ty
    xx, yy = np.meshgrid(x, y)
    view = np.stack([xx, yy, -np.ones_like(xx)], axis=-1)
    world = view[..., 0:1] * right + view[..., 1:2] * up + view[..., 2:3] * back
    norm = np.linalg.norm(world, axis=-1, keepdims=True)
    return world / norm, 1.0 / norm[..., 0]     # |z_view| per unit distance along the ray


def encode_depth_normals(depth: np.ndarray, normal_view: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """UnityCG EncodeDepthNormal, stored in RGBA8 (UNORM rounding); sky is Unity's clear colour."""
    n = normal_view
    k = 1.7777
    enc = n[..., :2] / (n[..., 2:3] + 1.0)
    enc = enc / k * 0.5 + 0.5
    v = np.clip(depth, 0.0, 1.0 - 1e-7)
    ex = v - np.floor(v)
    ey = 255.0 * v - np.floor(255.0 * v)
    ex = ex - ey / 255.0
    out = np.concatenate([enc, ex[..., None], ey[..., None]], axis=-1)
    out = np.floor(np.clip(out, 0, 1) * 255.0 + 0.5).astype(np.uint8)
    out[~mask] = (128, 128, 255, 255)   # Unity clears depth-normals to (0.5, 0.5, 1, 1)
    return out


def gbuffer(scene: Scene, width: int, height: int) -> GBuffer:
    cam = scene.camera
    dirs, zscale = camera_rays(cam, width, height)
    o = np.broadcast_to(cam.position, (width * height, 3))
    t, nrm = intersect(scene, o, dirs.reshape(-1, 3))
    t = t.reshape(height, width)
    nrm = nrm.reshape(height, width, 3)
    zeye = t * zscale
    mask = np.isfinite(t) & (zeye < cam.far) & (zeye > cam.near)
    # Face the camera: a plane's declared normal may point away from the viewer.
    facing = np.einsum("hwc,hwc->hw", nrm, dirs)
    nrm = np.where((facing > 0)[..., None], -nrm, nrm)
    right, up, back = cam.basis()
    nview = np.stack([nrm @ right, nrm @ up, nrm @ back], axis=-1)
    depth = np.where(mask, zeye / cam.far, 1.0)
    pos = cam.position + dirs * np.where(mask, t, 0.0)[..., None]
    nview = np.where(mask[..., None], nview, (0.0, 0.0, 1.0))
    return GBuffer(depth, nview, mask, pos, np.where(mask[..., None], nrm, 0.0),
                   encode_depth_normals(depth, nview, mask))


# --- ground truth ---------------------------------------------------------------------------------

def distance_to(prim: dict, p: np.ndarray) -> np.ndarray:
    """Euclidean distance from points (N, 3) to a primitive's surface."""
    if prim["type"] == "plane":
        return np.abs((p - prim["point"]) @ prim["normal"])
    if prim["type"] == "sphere":
        return np.abs(np.linalg.norm(p - prim["center"], axis=1) - prim["radius"])
    lo, hi = prim["min"], prim["max"]
    outside = np.linalg.norm(np.maximum(0.0, np.maximum(lo - p, p - hi)), axis=1)
    inside = np.min(np.minimum(p - lo, hi - p), axis=1)
    return np.where(outside > 0, outside, np.abs(inside))


def _relevant(scene: Scene, p: np.ndarray, radius: float) -> np.ndarray:
    """Per point, a bitmask of the primitives a ray of length `radius` leaving it can hit.

    A primitive farther than the radius cannot be reached; the (convex) primitive the point lies
    on cannot be hit by a ray leaving it into the outward hemisphere.
    """
    bits = np.zeros(len(p), dtype=np.int64)
    for i, prim in enumerate(scene.primitives):
        dist = distance_to(prim, p)
        bits |= (((dist <= radius) & (dist > 1e-6)).astype(np.int64) << i)
    return bits


def _frame(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.where(np.abs(n[:, 0:1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    t = np.cross(n, a)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    return t, np.cross(n, t)


def ground_truth_at(scene: Scene, points: np.ndarray, normals: np.ndarray, radius: float,
                    rays: int = DEFAULT_RAYS, weighting: str = "uniform", seed: int = 0,
                    chunk: int = 1 << 18) -> tuple[np.ndarray, np.ndarray]:
    """Distance-limited ambient obscurance by Monte-Carlo ray casting: AO (1 = open) and std error.

    uniform: rays uniform over the normal's hemisphere, AO = 1 - P(hit within radius).
    cosine: rays cosine-weighted (Malley), the usual AO integral with a step falloff at `radius`.
    Stratified (jittered) samples per point; the reported standard error is the binomial bound
    sqrt(p (1 - p) / rays), which stratification only lowers.
    """
    if weighting not in ("uniform", "cosine"):
        raise ValueError(f"weighting must be 'uniform' or 'cosine', got {weighting!r}")
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    nrm = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(rays)))
    ns = side * side
    hits = np.zeros(len(pts))
    per = max(1, chunk // ns)
    groups = _relevant(scene, pts, radius)
    for bits in np.unique(groups):
        idx = np.flatnonzero(groups == bits)
        sub = Scene(scene.name, scene.doc, scene.camera,
                    tuple(pr for i, pr in enumerate(scene.primitives) if bits >> i & 1), radius, scene.source)
        for s in range(0, len(idx), per):
            sel = idx[s:s + per]
            hits[sel] = _count_hits(sub, pts[sel], nrm[sel], radius, rng, side, weighting)
    occ = hits / ns
    return 1.0 - occ, np.sqrt(occ * (1 - occ) / ns)


def _count_hits(scene: Scene, p: np.ndarray, n: np.ndarray, radius: float, rng: np.random.Generator,
                side: int, weighting: str) -> np.ndarray:
    ns = side * side
    m = len(p)
    if not scene.primitives:
        return np.zeros(m)
    gi, gj = np.meshgrid(np.arange(side), np.arange(side))
    u1 = (gi.ravel()[None, :] + rng.random((m, ns))) / side
    u2 = (gj.ravel()[None, :] + rng.random((m, ns))) / side
    phi = 2 * np.pi * u2
    cos_t = u1 if weighting == "uniform" else np.sqrt(1 - u1)
    sin_t = np.sqrt(np.maximum(0.0, 1 - cos_t ** 2))
    t, b = _frame(n)
    d = (sin_t * np.cos(phi))[..., None] * t[:, None] + (sin_t * np.sin(phi))[..., None] * b[:, None] \
        + cos_t[..., None] * n[:, None]
    o = np.repeat(p + n * 1e-7, ns, axis=0)
    dist, _ = intersect(scene, o, d.reshape(-1, 3), tmin=1e-7, tmax=radius)
    return np.isfinite(dist).reshape(m, ns).sum(axis=1)


@dataclass
class GroundTruth:
    ao: np.ndarray          # (H, W), 1 where there is no geometry
    stderr: np.ndarray      # (H, W)
    mask: np.ndarray
    radius: float
    rays: int
    weighting: str


def sample_grid(width: int, height: int, stride: int) -> np.ndarray:
    """The pixels a strided ground truth is cast at: one per stride x stride block, at its centre."""
    grid = np.zeros((height, width), bool)
    grid[stride // 2::stride, stride // 2::stride] = True
    return grid


def ground_truth(scene: Scene, width: int, height: int, rays: int = DEFAULT_RAYS, weighting: str = "uniform",
                 seed: int = 0, radius: float | None = None, use_cache: bool = True, stride: int = 1) -> GroundTruth:
    """Per-pixel ground truth for the scene at a resolution; cached on disk (deterministic).

    With `stride` > 1 only one pixel per stride x stride block is cast (phone resolutions): `mask`
    says which; the others hold 1 and must not be compared."""
    from .. import cache
    radius = scene.radius if radius is None else radius
    key = hashlib.sha256(json.dumps([scene.digest, width, height, rays, weighting, seed, radius, 2]
                                    + ([stride] if stride > 1 else [])).encode())
    gb = gbuffer(scene, width, height)
    m = gb.mask & sample_grid(width, height, stride) if stride > 1 else gb.mask

    def compute() -> dict[str, np.ndarray]:
        ao = np.ones((height, width))
        se = np.zeros((height, width))
        ao[m], se[m] = ground_truth_at(scene, gb.position[m], gb.normal_world[m], radius, rays, weighting, seed)
        return {"ao": ao, "stderr": se}
    z = cache.arrays("ground_truth", f"{scene.name}-{width}x{height}-{key.hexdigest()[:16]}", compute, use_cache)
    return GroundTruth(z["ao"], z["stderr"], m, radius, rays, weighting)


def shader_params(scene: Scene, width: int, height: int, falloff_fraction: float = 0.02,
                  noise_size: int = 16) -> dict[str, float]:
    """The paper's uniforms for this scene, so the shader's radius is the ground truth's.

    The shader offsets a sample by ray * _SampleRange / 2048 / depth in screen UV, with depth the
    linear 0..1 depth. A world distance R at eye depth z = depth * far spans R / (2 z tan(fov/2)) of
    the screen's height, so _SampleRange = 2048 R / (2 far tan(fov/2)) makes a unit kernel vector
    reach R (vertically; the paper scales x by the same UV amount, so horizontally it reaches
    R * aspect). Depth differences are in 0..1 depth too: _Area = 2048 R / far admits occluders up
    to R in front of the surface; _Falloff = 2048 * 0.02 R / far ignores the surface's own
    depth-quantisation noise. _NoiseFactor tiles an N x N noise texture once per N x N pixels.
    """
    cam = scene.camera
    return camera_params(cam.near, cam.far, cam.fov_y, scene.radius, width, height, falloff_fraction, noise_size)


def camera_params(near: float, far: float, fov_y: float, radius: float, width: int, height: int,
                  falloff_fraction: float = 0.02, noise_size: int = 16,
                  ortho: tuple[float, float] | None = None) -> dict[str, float]:
    """shader_params for any camera (near, far, vertical fov in degrees) and radius: the formulas of
    contract.toml, which the bundles' lutao-uniforms.js computes the same way. `ortho`: an
    orthographic camera's (half width, half height) in world units instead of the fov."""
    r = radius
    if ortho is not None:
        hx, hy = ortho[0] / far, ortho[1] / far
        return {
            "_SampleRange": 2048.0 * r / (2.0 * far * hy),
            "_Area": 2048.0 * r / far,
            "_Falloff": 2048.0 * falloff_fraction * r / far,
            "_NoiseFactor": width / float(noise_size),
            "_ProjectionParams": (1.0, near, far, 1.0 / far),
            "_CameraParams": (hx, hy, 1.0 / width, 1.0 / height),
            "_Orthographic": 1.0,
        }
    t = float(np.tan(np.radians(fov_y) / 2.0))
    return {
        "_SampleRange": 2048.0 * r / (2.0 * far * t),
        "_Area": 2048.0 * r / far,
        "_Falloff": 2048.0 * falloff_fraction * r / far,
        "_NoiseFactor": width / float(noise_size),
        "_ProjectionParams": (1.0, near, far, 1.0 / far),
        # The horizon-based pass rebuilds view-space positions: the frustum at unit depth, texel size.
        "_CameraParams": (t * width / height, t, 1.0 / width, 1.0 / height),
    }
