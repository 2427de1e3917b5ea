"""Scenes: exact G-buffers, and ground truth against closed forms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from harness import scenes
from harness.errors import LutaoError
from harness.scenes.scene import Camera, Scene, intersect


def _scene(prims: list[dict], radius: float = 1e3) -> Scene:
    cam = Camera(np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]), 60.0, 0.1, 10.0)
    return Scene("t", "", cam, tuple(prims), radius, repr(prims))


FLOOR = {"type": "plane", "point": np.zeros(3), "normal": np.array([0.0, 1.0, 0.0])}
WALL = {"type": "plane", "point": np.array([-1.0, 0.0, 0.0]), "normal": np.array([1.0, 0.0, 0.0])}


@pytest.mark.parametrize("weighting", ["uniform", "cosine"])
def test_open_plane_is_unoccluded(weighting: str) -> None:
    pts = np.random.default_rng(0).uniform(-5, 5, (50, 3)) * [1, 0, 1]
    ao, se = scenes.ground_truth_at(_scene([FLOOR]), pts, np.tile([0, 1, 0], (50, 1)), 1e3, 400, weighting)
    assert np.all(ao == 1.0) and np.all(se == 0.0)


@pytest.mark.parametrize("weighting", ["uniform", "cosine"])
def test_crease_interior_is_half_occluded_for_infinite_radius(weighting: str) -> None:
    # From a point on the floor, the infinite wall x = -1 covers the directions with dx < 0: half of
    # the hemisphere, and half of its cosine weight by symmetry.
    pts = np.array([[-0.5, 0.0, 0.0], [0.0, 0.0, 2.0], [3.0, 0.0, -1.0]])
    ao, se = scenes.ground_truth_at(_scene([FLOOR, WALL]), pts, np.tile([0, 1, 0], (3, 1)), 1e6, 2500, weighting)
    assert np.all(np.abs(ao - 0.5) <= 3 * se + 1e-3), (ao, se)


def test_point_beside_a_sphere_matches_the_closed_forms() -> None:
    c, r = np.array([1.0, 1.2, 0.0]), 0.4
    sphere = {"type": "sphere", "center": c, "radius": r}
    dist = np.linalg.norm(c)
    alpha = np.arcsin(r / dist)
    cos_theta = c[1] / dist
    assert np.arccos(cos_theta) + alpha < np.pi / 2        # the sphere lies wholly above the horizon
    p, n = np.zeros((1, 3)), np.array([[0.0, 1.0, 0.0]])
    s = _scene([FLOOR, sphere])
    ao_u, se_u = scenes.ground_truth_at(s, p, n, 1e6, 10000, "uniform")
    ao_c, se_c = scenes.ground_truth_at(s, p, n, 1e6, 10000, "cosine")
    # uniform: solid angle / 2 pi = 1 - cos(alpha); cosine: form factor cos(theta) sin^2(alpha)
    assert abs((1 - ao_u[0]) - (1 - np.cos(alpha))) <= 3 * se_u[0]
    assert abs((1 - ao_c[0]) - cos_theta * np.sin(alpha) ** 2) <= 3 * se_c[0]


def test_default_ray_count_gives_standard_error_at_most_one_percent() -> None:
    gt = scenes.ground_truth(scenes.load("crease"), 24, 24)
    assert gt.rays == scenes.scene.DEFAULT_RAYS and gt.stderr.max() <= 0.01
    assert gt.stderr.max() > 0    # the crease does occlude something


def test_ground_truth_is_seeded() -> None:
    s = scenes.load("contact")
    a = scenes.ground_truth(s, 16, 12, rays=100, use_cache=False)
    b = scenes.ground_truth(s, 16, 12, rays=100, use_cache=False)
    c = scenes.ground_truth(s, 16, 12, rays=100, seed=1, use_cache=False)
    assert np.array_equal(a.ao, b.ao) and not np.array_equal(a.ao, c.ao)


def test_gbuffer_of_a_facing_plane_is_exact() -> None:
    wall = {"type": "plane", "point": np.array([0.0, 0.0, -5.0]), "normal": np.array([0.0, 0.0, 1.0])}
    gb = scenes.gbuffer(_scene([wall]), 32, 24)
    assert gb.mask.all()
    np.testing.assert_allclose(gb.depth, 0.5)                 # z_eye 5 of far 10
    np.testing.assert_allclose(gb.normal_view, np.broadcast_to([0, 0, 1.0], gb.normal_view.shape), atol=1e-12)


def test_depth_normal_encoding_decodes_like_unitycg() -> None:
    gb = scenes.gbuffer(scenes.load("crease"), 64, 48)
    e = gb.encoded.astype(np.float64) / 255.0
    depth = e[..., 2] + e[..., 3] / 255.0
    k = 1.7777
    nn = np.stack([e[..., 0] * 2 * k - k, e[..., 1] * 2 * k - k, np.ones(depth.shape)], -1)
    g = 2.0 / np.sum(nn * nn, -1)
    n = np.stack([g * nn[..., 0], g * nn[..., 1], g - 1], -1)
    m = gb.mask
    assert np.abs(depth[m] - gb.depth[m]).max() < 1.0 / 255 / 255 + 1 / 255 / 2 * 1 / 255 * 2
    assert np.abs(n[m] - gb.normal_view[m]).max() < 0.03
    sky = scenes.gbuffer(scenes.load("sky"), 32, 32)
    assert (~sky.mask).any() and np.all(sky.encoded[~sky.mask] == (128, 128, 255, 255))


def test_box_and_sphere_intersections() -> None:
    box = {"type": "box", "min": np.array([-1.0, -1.0, -4.0]), "max": np.array([1.0, 1.0, -2.0])}
    sph = {"type": "sphere", "center": np.array([0.0, 0.0, -10.0]), "radius": 1.0}
    t, n = intersect(_scene([box, sph]), np.zeros((2, 3)), np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]))
    assert t[0] == pytest.approx(2.0) and np.allclose(n[0], [0, 0, 1]) and np.isinf(t[1])


def test_every_default_scene_loads_and_maps_parameters() -> None:
    assert {"contact", "crease", "steps", "sky", "grazing"} <= set(scenes.list_scenes())
    for name in scenes.list_scenes():
        s = scenes.load(name)
        p = scenes.shader_params(s, 64, 64)
        # a unit kernel vector at depth d reaches radius R: uv offset = R / (2 z tan(fov/2))
        d = 0.3
        z = d * s.camera.far
        assert p["_SampleRange"] / 2048 / d == pytest.approx(s.radius / (2 * z * np.tan(np.radians(s.camera.fov_y) / 2)))
        assert p["_Area"] / 2048 * s.camera.far == pytest.approx(s.radius)


def test_malformed_scene_names_the_file(tmp_path: Path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text('[camera]\nposition = [0, 0]\n')
    with pytest.raises(LutaoError, match=r"bad\.toml"):
        scenes.load(p)
    p.write_text('[camera]\nposition=[0,0,1]\ntarget=[0,0,0]\nfov_y=50\nnear=0.1\nfar=10\n[ssao]\nradius=1\n'
                 '[[primitive]]\ntype = "torus"\n')
    with pytest.raises(LutaoError, match="torus"):
        scenes.load(p)
    with pytest.raises(LutaoError, match="scenes: contact"):
        scenes.load("nope")
