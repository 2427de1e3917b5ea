"""float64, float32, and binary16 (every intermediate rounded to half, as mediump on Mali-400)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Precision:
    name: str
    dtype: type
    half: bool = False

    def q(self, x: np.ndarray | float) -> np.ndarray:
        """Round one operation's result to this precision."""
        a = np.asarray(x, dtype=self.dtype)
        return a.astype(np.float16).astype(self.dtype) if self.half else a

    def c(self, x: float) -> np.ndarray:
        """A constant as the shader holds it (a float32 literal; a binary16 value under mediump)."""
        return self.q(np.asarray(np.float32(x), dtype=self.dtype))


PRECISIONS: dict[str, Precision] = {
    "float64": Precision("float64", np.float64),
    "float32": Precision("float32", np.float32),
    "binary16": Precision("binary16", np.float32, half=True),
}
