"""lutgen: the reflection lookup table of Park's mobile SSAO, baked in NumPy (no GPU needed).

Layout (paper figures 4-5): n tiles of H x W side by side, (H, W*n, 4); tile i holds the reflection of
kernel[i] about noise texel (x, y) at column W*i + x, row y, row 0 = bottom (texture v = 0, Unity's
`GetPixel` order). Files on disk are flipped so a viewer shows them as the paper's figure 5.

    import lutgen
    lut = lutgen.bake_lut(lutgen.noise_texture(16, seed=0), lutgen.PAPER_KERNEL, "paper")
    lutgen.write("lut.png", lut, "rgba8", {"encoding": "paper", "noise_seed": 0})   # needs lutgen[io]

Only NumPy is required; `read`/`write` need OpenImageIO (`pip install 'lutgen[io]'`).
"""

from .bake import CODE_SCALE, ENCODINGS, Encoding, bake_lut, code_signs, decode_lut, reflect_rays, sign_codes
from .errors import LutgenError, MissingExtra
from .io import LutImage, read, suffix_for, write
from .kernels import PAPER_KERNEL, kernel, noise_bytes, noise_texture, rotation_noise, shader_kernel
from .mips import mip_chain, mip_chain_fixed8
from .storage import FORMATS, StorageFormat, from_storage, quantize, to_storage

__version__ = "0.2.0"

__all__ = ["CODE_SCALE", "ENCODINGS", "FORMATS", "PAPER_KERNEL", "Encoding", "LutImage", "LutgenError",
           "MissingExtra", "StorageFormat", "__version__", "bake_lut", "code_signs", "decode_lut", "from_storage",
           "kernel", "mip_chain", "mip_chain_fixed8", "noise_bytes", "noise_texture", "quantize", "read",
           "reflect_rays", "rotation_noise", "shader_kernel", "sign_codes", "suffix_for", "to_storage", "write"]
