# Benchmarks (opt-in, not tests). Peers are linked here only.
