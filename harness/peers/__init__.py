"""The AO methods web engineers pick today, measured beside lutao's on lutao's scenes: three.js's
GTAOPass and SSAOPass, N8AO, Babylon.js's SSAO2 and SSAO render pipelines (peers.toml).

Each lutao scene is rebuilt in the peer's engine from its TOML (scene_spec.py, one small generator
per engine in web/), checked against lutao's own G-buffer, drawn headless in Chromium with only the
AO read back (run.py), scored by lutao's own score and timed in interleaved rounds beside lutao's
bundles in the same engine (`lutao peers`, report.py)."""
