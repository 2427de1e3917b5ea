"""lutgen: figure 4 by hand, storage formats, files, degenerate input."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import lutgen
from lutgen.bake import sign_codes

from .conftest import lutao


def _noise(c: tuple[float, float, float]) -> np.ndarray:
    return np.array([[c]], dtype=np.float64)


def test_bake_matches_figure_4_worked_by_hand() -> None:
    # kernel[0] = (0.5381, 0.1856, -0.4319), raw noise colour r = (0.2, 0.4, 0.6):
    # s.r = 0.10762 + 0.07424 - 0.25914 = -0.07728; ray = s + 0.15456 r = (0.569012, 0.247424, -0.339164)
    lut = lutgen.bake_lut(_noise((0.2, 0.4, 0.6)), lutgen.PAPER_KERNEL[:1], "paper")
    np.testing.assert_allclose(lut[0, 0], [0.569012, 0.247424, 0.339164, 1 / 256], atol=2e-6)
    # kernel[3] = (-0.6999, -0.0451, -0.0019), r = (1, 1, 1): s.r = -0.7469, ray = s + 1.4938:
    # (0.7939, 1.4487, 1.4919) -- longer than 1, so it clips in any UNORM texture.
    lut = lutgen.bake_lut(_noise((1.0, 1.0, 1.0)), lutgen.PAPER_KERNEL[3:4], "paper")
    np.testing.assert_allclose(lut[0, 0], [0.7939, 1.4487, 1.4919, 0.0], atol=2e-6)
    # corrected: r = normalize(2c - 1) = (1,1,1)/sqrt(3); s.r = -0.431223; ray = s + 0.497933:
    # (-0.201967, 0.452833, 0.496033) -> code 4 (x < 0)
    lut = lutgen.bake_lut(_noise((1.0, 1.0, 1.0)), lutgen.PAPER_KERNEL[3:4], "corrected")
    np.testing.assert_allclose(lut[0, 0], [0.201967, 0.452833, 0.496033, 4 / 256], atol=2e-6)


def test_layout_tiles_side_by_side_row_zero_at_bottom() -> None:
    noise = lutgen.noise_texture(16, 3)
    lut = lutgen.bake_lut(noise, lutgen.PAPER_KERNEL, "paper")
    assert lut.shape == (16, 256, 4) and lut.dtype == np.float32
    i, x, y = 5, 3, 11
    s, r = lutgen.PAPER_KERNEL[i].astype(np.float64), noise[y, x]
    ray = s - 2 * r * (s @ r)
    np.testing.assert_allclose(lut[y, 16 * i + x, :3], np.abs(ray), rtol=1e-6)
    assert lut[y, 16 * i + x, 3] * 256 == sign_codes(ray)


def test_decode_inverts_every_encoding() -> None:
    noise = lutgen.noise_texture(16, 1)
    for enc in lutgen.ENCODINGS:
        lut = lutgen.bake_lut(noise, lutgen.PAPER_KERNEL, enc)
        rays = lutgen.bake.reflect_rays(noise, lutgen.PAPER_KERNEL, enc)
        np.testing.assert_allclose(lutgen.decode_lut(lut, enc), rays, atol=1e-6)


ALL_CODES = np.array([[[(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]]])


def _code_texels() -> np.ndarray:
    rays = ALL_CODES.reshape(1, 8, 3)
    t = np.concatenate([np.abs(rays), (sign_codes(rays) / 256.0)[..., None]], axis=-1)
    assert sorted(sign_codes(rays).ravel().tolist()) == list(range(8))
    return t


@pytest.mark.parametrize("fmt", ["rgba8", "srgb8a8", "rgba16f", "rgba32f"])
def test_all_eight_sign_codes_survive(fmt: str) -> None:
    t = _code_texels()
    dec = lutgen.decode_lut(lutgen.quantize(t, fmt), "paper")
    assert np.array_equal(np.sign(dec), np.sign(ALL_CODES.reshape(1, 8, 3)))


@pytest.mark.parametrize("fmt", ["rgba4", "rgb5a1"])
def test_low_alpha_formats_destroy_the_sign_code(fmt: str) -> None:
    t = _code_texels()
    q = lutgen.quantize(t, fmt)
    assert np.all(q[..., 3] == 0.0)   # code/256 <= 7/256 rounds to zero with 4 or 1 alpha bits
    dec = lutgen.decode_lut(q, "paper")
    lost = np.any(np.sign(dec) != np.sign(ALL_CODES.reshape(1, 8, 3)), axis=-1)
    assert lost.sum() == 7            # only code 0 (all positive) survives


def test_quantize_is_unorm_rounding_and_srgb_on_rgb_only() -> None:
    v = np.array([[0.5, 0.5, 0.5, 0.5]])
    np.testing.assert_allclose(lutgen.quantize(v, "rgba8"), 128 / 255)
    np.testing.assert_allclose(lutgen.quantize(v, "rgba4"), 8 / 15)
    q = lutgen.quantize(v, "rgb5a1")
    np.testing.assert_allclose(q[0, :3], 16 / 31, rtol=1e-6)
    assert q[0, 3] == 1.0
    s = lutgen.quantize(v, "srgb8a8")[0]
    np.testing.assert_allclose(s[3], 128 / 255)                     # alpha stays linear
    srgb_byte = round((1.055 * 0.5 ** (1 / 2.4) - 0.055) * 255)    # 188
    np.testing.assert_allclose(s[0], ((srgb_byte / 255 + 0.055) / 1.055) ** 2.4, rtol=1e-6)
    assert lutgen.quantize(np.array([[1 / 3, 0, 0, 0]]), "rgba16f")[0, 0] == np.float32(np.float16(1 / 3))


TOL = {"rgba8": 0.5 / 255 + 1e-6, "srgb8a8": 0.5 / 255 * 2.5, "rgba16f": 1e-3, "rgba32f": 1e-6}


@settings(max_examples=60, deadline=None)
@given(s=st.tuples(*[st.floats(-0.95, 0.95)] * 3), c=st.tuples(*[st.integers(0, 255)] * 3),
       enc=st.sampled_from(["corrected", "biased"]), fmt=st.sampled_from(sorted(TOL)))
def test_decode_quantize_encode_round_trip(s: tuple, c: tuple, enc: str, fmt: str) -> None:
    # Kernel vectors lie in the unit ball, so a reflected ray fits a UNORM texel.
    mirror = np.array(c) / 255 * 2 - 1 if lutgen.ENCODINGS[enc].mirror == "normalized" else np.array(c) / 255
    assume(np.linalg.norm(s) <= 1.0 and np.linalg.norm(mirror) > 1e-3)
    kern = np.array([s], dtype=np.float32)
    noise = _noise(tuple(np.array(c) / 255))
    v = lutgen.bake.reflect_rays(noise, kern, enc)
    got = lutgen.decode_lut(lutgen.quantize(lutgen.bake_lut(noise, kern, enc), fmt), enc)
    tol = TOL[fmt] * (2 if enc == "biased" else 1)
    if enc == "corrected" and fmt in ("rgba8", "srgb8a8"):
        # A component that rounds to zero has no sign left to get wrong.
        small = np.abs(v) < tol
        np.testing.assert_array_equal(np.sign(got)[~small], np.sign(v)[~small])
    np.testing.assert_allclose(got, v, atol=tol)


@settings(max_examples=40, deadline=None)
@given(c=st.tuples(*[st.integers(0, 255)] * 3), i=st.integers(0, 15))
def test_paper_lut_clips_where_the_ray_is_longer_than_one(c: tuple, i: int) -> None:
    noise = _noise(tuple(np.array(c) / 255))
    rays = lutgen.bake.reflect_rays(noise, lutgen.PAPER_KERNEL[i:i + 1], "paper")
    q = lutgen.quantize(lutgen.bake_lut(noise, lutgen.PAPER_KERNEL[i:i + 1], "paper"), "rgba8")
    np.testing.assert_allclose(q[..., :3], np.minimum(np.abs(rays), 1.0), atol=0.5 / 255 + 1e-6)


@pytest.mark.parametrize("bad, msg", [
    (np.full((4, 4, 3), 127.5 / 255), "zero vector"),
    (np.full((4, 4, 3), np.nan), "NaN"),
    (np.zeros((4, 4)), "shape"),
    (np.full((4, 4, 3), 2.0), r"\[0, 1\]"),
])
def test_degenerate_noise_is_rejected(bad: np.ndarray, msg: str) -> None:
    with pytest.raises(ValueError, match=msg):
        lutgen.bake_lut(bad, lutgen.PAPER_KERNEL, "corrected")


def test_black_noise_texel_cannot_be_normalized() -> None:
    # normalize(c) of a black texel is 0/0: the original shader makes NaN there; lutgen refuses.
    with pytest.raises(ValueError, match="zero vector"):
        lutgen.bake_lut(np.zeros((2, 2, 3)), lutgen.PAPER_KERNEL, "normalized")
    assert np.all(np.isfinite(lutgen.bake_lut(np.zeros((2, 2, 3)), lutgen.PAPER_KERNEL, "paper")))


def test_bad_kernel_encoding_and_format_are_rejected() -> None:
    n = lutgen.noise_texture(4)
    with pytest.raises(ValueError, match="kernel"):
        lutgen.bake_lut(n, np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="valid encodings"):
        lutgen.bake_lut(n, encoding="nope")
    with pytest.raises(ValueError, match="valid formats"):
        lutgen.quantize(np.zeros((1, 4)), "rgb10a2")


def test_no_lut_holds_nan() -> None:
    for seed in range(5):
        for enc in lutgen.ENCODINGS:
            assert np.all(np.isfinite(lutgen.bake_lut(lutgen.noise_texture(16, seed), lutgen.kernel(32, seed), enc)))


def test_kernels_are_seeded_and_bounded() -> None:
    a, b = lutgen.kernel(32, 7), lutgen.kernel(32, 7)
    assert np.array_equal(a, b) and not np.array_equal(a, lutgen.kernel(32, 8))
    assert a.shape == (32, 3) and a.dtype == np.float32 and np.all(np.linalg.norm(a, axis=1) <= 1.0 + 1e-6)
    assert np.all(lutgen.kernel(16, 1, "hemisphere")[:, 2] >= 0)
    assert lutgen.PAPER_KERNEL.shape == (16, 3)
    n = lutgen.noise_texture(16, 0)
    assert n.shape == (16, 16, 3) and np.allclose(n * 255, np.round(n * 255))


@pytest.mark.parametrize("fmt", list(lutgen.FORMATS))
def test_file_round_trip_keeps_what_the_gpu_would_sample(tmp_path: Path, fmt: str) -> None:
    lut = lutgen.bake_lut(lutgen.noise_texture(16, 2), lutgen.PAPER_KERNEL, "paper")
    p = lutgen.write(tmp_path / f"lut{lutgen.io.suffix_for(fmt)}", lut, fmt,
                     {"encoding": "paper", "samples": 16, "noise_size": 16, "noise_seed": 2, "kernel": "paper"})
    back = lutgen.read(p)
    assert back.fmt == fmt and back.meta["encoding"] == "paper" and back.meta["noise_seed"] == 2
    assert np.array_equal(back.lut, lutgen.quantize(lut, fmt))


def test_file_is_flipped_for_viewers_and_alpha_is_not_premultiplied(tmp_path: Path) -> None:
    lut = lutgen.bake_lut(lutgen.noise_texture(16, 2), lutgen.PAPER_KERNEL, "paper")
    p = lutgen.write(tmp_path / "lut.png", lut, "rgba8", {"encoding": "paper"})
    cfg = oiio.ImageSpec()
    cfg.attribute("oiio:UnassociatedAlpha", 1)
    raw = oiio.ImageInput.open(str(p), cfg).read_image("uint8")
    assert np.array_equal(raw[0], lutgen.to_storage(lut, "rgba8")[-1].astype(np.uint8))   # top row = v = 1
    # OpenImageIO's default PNG read premultiplies: a paper LUT read that way loses its RGB.
    naive = oiio.ImageInput.open(str(p)).read_image("uint8")
    assert not np.array_equal(naive, raw)


def test_malformed_files_are_rejected_with_the_file_name(tmp_path: Path) -> None:
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png at all")
    with pytest.raises(ValueError, match=r"junk\.png"):
        lutgen.read(junk)
    plain = tmp_path / "plain.png"
    oiio.ImageBuf(np.zeros((16, 256, 4), np.float32)).write(str(plain), "uint8")
    with pytest.raises(ValueError, match=r"plain\.png"):
        lutgen.read(plain)
    lut = lutgen.bake_lut(lutgen.noise_texture(16, 2), lutgen.PAPER_KERNEL, "paper")
    with pytest.raises(ValueError, match=r"metadata says samples = 8, the LUT has 16"):
        lutgen.write(tmp_path / "wrong.png", lut, "rgba8", {"encoding": "paper", "samples": 8, "noise_size": 16})
    # A file whose metadata another writer got wrong.
    wrong = tmp_path / "wrong.png"
    spec = oiio.ImageSpec(256, 16, 4, "uint8")
    spec.attribute("ImageDescription", '{"lutgen": {"format": "rgba8", "encoding": "paper", "samples": 8, '
                   '"noise_size": 16}}')
    out = oiio.ImageOutput.create(str(wrong))
    assert out.open(str(wrong), spec) and out.write_image(np.zeros((16, 256, 4), np.uint8)) and out.close()
    with pytest.raises(ValueError, match=r"need 128x16"):
        lutgen.read(wrong)
    sizeless = tmp_path / "sizeless.png"
    spec.attribute("ImageDescription", '{"lutgen": {"format": "rgba8", "encoding": "paper"}}')
    out = oiio.ImageOutput.create(str(sizeless))
    assert out.open(str(sizeless), spec) and out.write_image(np.zeros((16, 256, 4), np.uint8)) and out.close()
    with pytest.raises(ValueError, match=r"sizeless\.png: its metadata lacks samples"):
        lutgen.read(sizeless)
    with pytest.raises(ValueError, match=r"\.exr"):
        lutgen.write(tmp_path / "x.png", lut, "rgba16f")


def test_bake_cli_writes_a_readable_lut_and_rejects_bad_input(tmp_path: Path) -> None:
    out = tmp_path / "l.exr"
    res = lutao("bake", "-o", str(out), "--encoding", "corrected", "--format", "rgba16f", "--seed", "3",
                "--samples", "8")
    assert res.returncode == 0, res.stderr
    back = lutgen.read(out)
    assert back.lut.shape == (16, 128, 4) and back.meta["samples"] == 8
    res = lutao("bake", "-o", str(tmp_path / "x.png"), "--encoding", "nope")
    assert res.returncode == 2 and "valid encodings" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "x.png").exists()


def test_large_bake_has_the_documented_shape() -> None:
    # The 50 ms floor is measured by bench/bake_lut.py; here only that the shape is right.
    lut = lutgen.bake_lut(lutgen.noise_texture(64, 0), lutgen.kernel(64, 0))
    assert lut.shape == (64, 64 * 64, 4) and math.isfinite(float(lut.sum()))
