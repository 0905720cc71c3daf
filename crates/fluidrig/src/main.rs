fn main() -> std::process::ExitCode {
    tune_malloc();
    quiet_closed_stdout();
    fluidrig::cli::run(std::env::args_os())
}

/// `fluidrig ... | head`: once the reader has gone, printing to stdout fails with a
/// broken pipe and `println!` panics. That is no error of the run: end quietly with
/// status 0, as `head` asked (issue 22). Every other panic reports as usual.
fn quiet_closed_stdout() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.contains("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(0);
        }
        report(info);
    }));
}

/// glibc gives each thread that allocates an arena of its own (up to 8 per core) and
/// keeps the blocks freed there for that arena: the worker threads' transient arrays
/// then raise the peak memory. Measured on the 1M-particle dam break (`fluidrig bench
/// speed --sizes 1000000 --steps 10`): 388-398 B per fluid particle on 2 threads
/// against 334 on one; 336 on 2 threads with one arena, at the same speed. A
/// `MALLOC_ARENA_MAX` in the environment is left to rule.
///
/// Its mmap threshold is fixed at 16 KiB: the neighbour lists are some 8,000 blocks of
/// 4-40 KiB that grow by reallocation while a flow develops; on the heap each growth
/// leaves a hole the other blocks are too large to reuse, so the peak memory crept up
/// (1M-particle dam break after 0.057 s of flow: 407 B per fluid particle, with 351 at
/// its start and 130 of it lists), while mapped blocks grow in place (mremap) and give
/// their pages back when freed: 370 at the same point. glibc's own threshold starts at
/// 128 KiB and rises to the largest block freed. `MALLOC_MMAP_THRESHOLD_` rules if set.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn tune_malloc() {
    if std::env::var_os("MALLOC_ARENA_MAX").is_none() {
        // SAFETY: mallopt only sets a parameter of the allocator, before any thread
        // of this process has started.
        unsafe { libc::mallopt(libc::M_ARENA_MAX, 1) };
    }
    if std::env::var_os("MALLOC_MMAP_THRESHOLD_").is_none() {
        // SAFETY: as above.
        unsafe { libc::mallopt(libc::M_MMAP_THRESHOLD, 16 * 1024) };
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn tune_malloc() {}
