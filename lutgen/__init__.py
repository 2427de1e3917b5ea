"""lutgen: the paper's reflection lookup table, baked in NumPy (no GL needed).

Layout (paper figures 4-5): n tiles of H x W side by side, (H, W*n, 4); tile i holds the reflection of
kernel[i] about noise texel (x, y) at column W*i + x, row y, row 0 = bottom (texture v = 0, Unity's
`GetPixel` order). Files on disk are flipped so a viewer shows them as the paper's figure 5.
"""

from .bake import ENCODINGS, Encoding, bake_lut, decode_lut
from .io import read, write
from .kernels import PAPER_KERNEL, kernel, noise_bytes, noise_texture
from .storage import FORMATS, StorageFormat, from_storage, quantize, to_storage

__all__ = ["ENCODINGS", "FORMATS", "PAPER_KERNEL", "Encoding", "StorageFormat", "bake_lut", "decode_lut",
           "from_storage", "kernel", "noise_bytes", "noise_texture", "quantize", "read", "to_storage", "write"]
