"""lutao harness: toolchain driver, runners, reference model, scenes, matrix, bench and report.

Where lutao's own data is (packaged in a wheel, or a source checkout) is `harness.assets`' to say."""
