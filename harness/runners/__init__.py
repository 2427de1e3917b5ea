"""Runners: draw one full-screen pass of a generated program on a real renderer, read it back.

Both take the same inputs (common.DrawInputs) and return float32 (H, W, 4) with row 0 = bottom,
the GL convention every array in lutao uses.
"""
