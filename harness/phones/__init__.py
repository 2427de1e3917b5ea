"""The paper's two phones: their GPUs' compilers (Mesa lima, ir3), the programs they run, a cost model."""
