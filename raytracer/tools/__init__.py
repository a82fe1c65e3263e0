"""Measurement tools, never imported by the runtime: the benchmark (bench, bench_scenes, stage_probes),
the error-against-time report (report, compare)."""
