"""Sample kernels and the noise texture."""

from __future__ import annotations

import numpy as np

from .errors import LutgenError

# The paper's (and Babylon.js SSAORenderingPipeline's) 16-vector kernel, from paper figure 2.
PAPER_KERNEL = np.array([
    (0.5381, 0.1856, -0.4319), (0.1379, 0.2486, 0.4430), (0.3371, 0.5679, -0.0057),
    (-0.6999, -0.0451, -0.0019), (0.0689, -0.1598, -0.8547), (0.0560, 0.0069, -0.1843),
    (-0.0146, 0.1402, 0.0762), (0.0100, -0.1924, -0.0344), (-0.3577, -0.5301, -0.4358),
    (-0.3169, 0.1063, 0.0158), (0.0103, -0.5869, 0.0046), (-0.0897, -0.4940, 0.3287),
    (0.7119, -0.0154, -0.0918), (-0.0533, 0.0596, -0.5411), (0.0352, -0.0631, 0.5460),
    (-0.4776, 0.2847, -0.0271),
], dtype=np.float32)
PAPER_KERNEL.setflags(write=False)

DISTRIBUTIONS = ("sphere", "hemisphere")


def kernel(n: int, seed: int = 0, distribution: str = "sphere") -> np.ndarray:
    """n kernel vectors, float32 (n, 3).

    Directions are uniform on the unit sphere ("sphere", like the paper's kernel, whose z takes both
    signs) or on the +z hemisphere ("hemisphere"). Lengths grow as 0.1 + 0.9 (i/n)^2, so more
    samples fall close to the centre (the usual SSAO kernel scaling); the order is shuffled so any
    prefix of the kernel is spread over all lengths. The paper's shader flips each ray into the
    normal's hemisphere itself, so either distribution works with it.
    """
    if n < 1:
        raise LutgenError(f"kernel: n must be >= 1, got {n}")
    if distribution not in DISTRIBUTIONS:
        raise LutgenError(f"kernel: unknown distribution {distribution!r}; valid: {', '.join(DISTRIBUTIONS)}")
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    if distribution == "hemisphere":
        d[:, 2] = np.abs(d[:, 2])
    scale = 0.1 + 0.9 * (np.arange(n) / n) ** 2
    scale = scale[rng.permutation(n)]
    return (d * scale[:, None]).astype(np.float32)


def shader_kernel(n: int) -> np.ndarray:
    """The kernel a SAMPLES=n shader variant uses: the paper's for 16, kernel(n, seed=0) otherwise."""
    return PAPER_KERNEL if n == 16 else kernel(n, seed=0)


def noise_texture(size: int = 16, seed: int = 0) -> np.ndarray:
    """An RGB8 random texture as a shader reads it: float64 (size, size, 3) of k/255, row 0 = bottom."""
    if size < 1:
        raise LutgenError(f"noise_texture: size must be >= 1, got {size}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise LutgenError(f"noise_texture: the seed must be a whole number >= 0, got {seed!r}")
    rng = np.random.default_rng(seed)
    return rng.integers(0, 256, size=(size, size, 3)).astype(np.float64) / 255.0


def noise_bytes(size: int = 16, seed: int = 0) -> np.ndarray:
    """The same texture as stored in an RGB8 upload: uint8 (size, size, 3), row 0 = bottom."""
    return np.round(noise_texture(size, seed) * 255).astype(np.uint8)


# The rotation tile's order (issue 28, bench/contact_hatch.py "even rows"): value 4 L(x, y) + y, L the
# Latin square 0123/1032/2301/3210. Every 4x4 window of the repeated tile holds all 16 values, every
# row k the evenly spaced k, k + 4, k + 8, k + 12 and every column one of each quarter, so a 4x4 blur
# (or, on a floor seen edge-on, one row of it) averages an even set of rotations: no period-16 hatch.
LATIN4 = np.array([[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]])
ROTATION_ORDER = 4 * LATIN4 + np.arange(4)[:, None]
NOISE_ENCODINGS = ("angle", "unit")


def rotation_noise(size: int = 16, period: float = 0.25, encoding: str = "angle") -> np.ndarray:
    """The 16 rotations (value + 0.5) / 16 of `period` (a fraction of a turn: a quarter for 4
    directions), in ROTATION_ORDER's 4x4 tile repeated to `size`, as RGB8 bytes (size, size, 3), row
    0 = bottom. `encoding` is how the shader reads a texel: "angle", R = the rotation in turns (hbao:
    angle = R * 2 pi); "unit", RG = (cos, sin) * 0.5 + 0.5 (DIRECTION_FROM_NOISE: normalize(RG * 2 - 1)).
    The channels a program does not read are 0.5."""
    if size < 4 or size % 4:
        raise LutgenError(f"rotation_noise: size must be a multiple of 4, got {size}")
    if not 0 < period <= 1:
        raise LutgenError(f"rotation_noise: period must be in (0, 1] of a turn, got {period}")
    if encoding not in NOISE_ENCODINGS:
        raise LutgenError(f"rotation_noise: encoding {encoding!r}; valid: {', '.join(NOISE_ENCODINGS)}")
    turn = (ROTATION_ORDER + 0.5) / 16.0 * period
    t = np.full((4, 4, 3), 0.5)
    if encoding == "unit":
        t[..., 0], t[..., 1] = np.cos(2 * np.pi * turn) * 0.5 + 0.5, np.sin(2 * np.pi * turn) * 0.5 + 0.5
    else:
        t[..., 0] = turn
    return np.round(np.tile(t, (size // 4, size // 4, 1)) * 255).astype(np.uint8)
