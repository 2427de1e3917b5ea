"""`lutao matrix --shader FILE.hlsl` / `--src DIR` / `--programs BUILD`: the conformance run for a
shader of the user's own. Its stages, one module each, in the order data flows:

programs (a `lutao build --shader/--src` folder -> drawable programs, lutao's vertex stage)
  -> inputs (--input images through OpenImageIO, --uniform values, --sampler states)
  -> draw (every target on its runtime here: llvmpipe GL, lavapipe wgpu)
  -> judge (the differential oracle: every target against the others' median; --expect golden images
     and --model NumPy models, idiff-style fail/warn/percent bars from thresholds.toml)
  -> run (images, heat maps, results.json, the exit code)."""
