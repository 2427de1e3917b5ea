"""The stages one configuration goes through, each a module with one job:

inputs (scene G-buffer, noise, LUT with the renderer's quirks and upload formats) -> render (runner
dispatch) -> oracle (the NumPy reference model) -> compare (OpenImageIO metrics) -> verdict
(thresholds.toml) -> artifacts (images, heat maps).

The matrix strings them together per cell (matrix/execute.py); bench and stability call them directly.
"""
