"""lutgen: the paper's reflection lookup table, baked in NumPy (no GL needed).

Layout (paper figures 4-5): n tiles of H x W side by side, (H, W*n, 4); tile i holds the reflection of
kernel[i] about noise texel (x, y) at column W*i + x, row y, row 0 = bottom (texture v = 0, Unity's
`GetPixel` order). Files on disk are flipped so a viewer shows them as the paper's figure 5.
"""

from .bake import CODE_SCALE, ENCODINGS, Encoding, bake_lut, code_signs, decode_lut, sign_codes
from .errors import LutgenError
from .io import LutImage, read, write
from .kernels import PAPER_KERNEL, kernel, noise_bytes, noise_texture
from .mips import mip_chain, mip_chain_fixed8
from .storage import FORMATS, StorageFormat, from_storage, quantize, to_storage

__all__ = ["CODE_SCALE", "ENCODINGS", "FORMATS", "PAPER_KERNEL", "Encoding", "LutImage", "LutgenError", "StorageFormat",
           "bake_lut", "code_signs", "decode_lut", "from_storage", "kernel", "mip_chain", "mip_chain_fixed8",
           "noise_bytes", "noise_texture", "quantize", "read", "sign_codes", "to_storage", "write"]
