"""What a screen-space method cannot match in the ground truth (issue 28): the ground truth's own rays
(uniform over the normal's hemisphere, a hit within R counts; 64 stratified per pixel) tested not
against the scene but against the one layer the G-buffer holds -- each pixel's surface as its tangent
plane, infinitely thick behind it; off-screen is open. `one layer - GT`, mean over each scene's mask:
negative where the layer's assumed thickness over-occludes (the sphere of contact as a column),
positive where hidden layers and off-screen geometry occlude in the ground truth alone (the crease's
walls behind the box). Writes /tmp/hbao_layers.json, which bench/hbao_bias.py prints beside its bias.
320x180, R = 0.5 and 1.5; about 8 minutes on two cores.

    .venv/bin/python bench/hbao_layers.py

Measured (one layer - GT) at R = 0.5 / 1.5: contact -0.014 / -0.029, crease +0.003 / +0.025,
grazing -0.006 / -0.011, sky -0.008 / -0.006, steps -0.010 / -0.013.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import dataclasses
import json

import numpy as np

from harness import scenes
from harness.scenes.scene import _frame

W, H = 320, 180


def one_layer_ao(sc: scenes.Scene, width: int, height: int, radius: float, side: int = 8, steps: int = 48,
                 seed: int = 0) -> np.ndarray:
    """AO (H, W) from the ground truth's rays marched (steps points to `radius`) against the G-buffer's layer."""
    gb = scenes.gbuffer(sc, width, height)
    cam = sc.camera
    right, up, back = cam.basis()
    ty = np.tan(np.radians(cam.fov_y) / 2)
    tx = ty * width / height
    m = gb.mask
    # Each pixel's plane, its normal turned to the camera.
    planes_p = gb.position
    planes_n = gb.normal_world.copy()
    away = np.einsum("hwc,hwc->hw", planes_n, planes_p - cam.position) > 0
    planes_n = np.where(away[..., None], -planes_n, planes_n)
    P, N = planes_p[m], planes_n[m]
    rng = np.random.default_rng(seed)
    ns = side * side
    occluded = np.zeros(len(P))
    t_axis, b_axis = _frame(N)
    gi, gj = np.meshgrid(np.arange(side), np.arange(side))
    ts = (np.arange(steps) + 0.5) / steps * radius
    for s0 in range(0, len(P), 2048):
        sl = slice(s0, s0 + 2048)
        p, n, ta, ba = P[sl], N[sl], t_axis[sl], b_axis[sl]
        k = len(p)
        u1 = (gi.ravel()[None] + rng.random((k, ns))) / side
        u2 = (gj.ravel()[None] + rng.random((k, ns))) / side
        phi = 2 * np.pi * u2
        ct = u1                     # uniform over the hemisphere, as scene.ground_truth's default
        st = np.sqrt(1 - ct * ct)
        d = ((st * np.cos(phi))[..., None] * ta[:, None] + (st * np.sin(phi))[..., None] * ba[:, None]
             + ct[..., None] * n[:, None])
        hit = np.zeros((k, ns), bool)
        for tv in ts:
            q = p[:, None] + n[:, None] * 1e-6 + d * tv
            rel = q - cam.position
            vx, vy, vz = rel @ right, rel @ up, rel @ back
            with np.errstate(divide="ignore", invalid="ignore"):
                ux = (vx / -vz / tx + 1) / 2
                uy = (vy / -vz / ty + 1) / 2
            on = (vz < 0) & (ux >= 0) & (ux < 1) & (uy >= 0) & (uy < 1)
            ix = np.where(on, np.clip((ux * width).astype(int), 0, width - 1), 0)
            iy = np.where(on, np.clip((uy * height).astype(int), 0, height - 1), 0)
            dist = np.linalg.norm(rel, axis=-1)
            u = rel / dist[..., None]
            pn = planes_n[iy, ix]
            with np.errstate(divide="ignore", invalid="ignore"):
                t_plane = (np.einsum("...c,...c->...", planes_p[iy, ix] - cam.position, pn)
                           / np.einsum("...c,...c->...", u, pn))
            hit |= on & m[iy, ix] & (dist > t_plane + 1e-5 * dist)
        occluded[sl] = hit.mean(1)
    ao = np.ones((height, width))
    ao[m] = 1 - occluded
    return ao


if __name__ == "__main__":
    out = {}
    for R in (0.5, 1.5):
        for name in scenes.list_scenes():
            sc = dataclasses.replace(scenes.load(name), radius=R)
            gt = scenes.ground_truth(sc, W, H, radius=R)
            layer = one_layer_ao(sc, W, H, R)
            out[f"{name} R={R}"] = float((layer - gt.ao)[gt.mask].mean())
            print(name, R, "one layer - GT", round(out[f"{name} R={R}"], 4), flush=True)
    Path("/tmp/hbao_layers.json").write_text(json.dumps(out, indent=1))
