"""The image comparison every verdict rests on: masks, thresholds, and a bad input rejected."""

from __future__ import annotations

import numpy as np
import pytest

from harness.stages.compare import compare


def test_metrics_over_the_mask_only() -> None:
    a = np.zeros((4, 4), np.float32)
    b = np.zeros((4, 4), np.float32)
    a[0, 0] = 0.5          # one wrong pixel inside the mask
    a[3, 3] = 1.0          # one outside it
    mask = np.ones((4, 4), bool)
    mask[3, 3] = False
    m = compare(a, b, fail=0.1, warn=0.01, mask=mask)
    assert m["pixels"] == 15 and m["max"] == pytest.approx(0.5)
    assert m["fail_percent"] == pytest.approx(100 / 15) and m["mean"] == pytest.approx(0.5 / 15)
    assert m["psnr"] == pytest.approx(20 * np.log10(1 / np.sqrt(0.25 / 15)))


def test_identical_images_and_nan_pixels() -> None:
    a = np.full((3, 3), 0.25, np.float32)
    assert compare(a, a, 0.1, 0.01)["psnr"] is None and compare(a, a, 0.1, 0.01)["fail_percent"] == 0
    bad = a.copy()
    bad[1, 1] = np.nan
    assert compare(bad, a, 0.1, 0.01)["fail_percent"] > 0     # NaN is a failing pixel, never a pass


def test_shape_mismatch_is_rejected() -> None:
    with pytest.raises(ValueError, match="shape"):
        compare(np.zeros((2, 2)), np.zeros((2, 3)), 0.1, 0.01)
