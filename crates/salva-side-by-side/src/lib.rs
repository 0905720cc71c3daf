//! Only the benchmark in `benches/` (cargo bench -p salva-side-by-side).
