fn main() -> std::process::ExitCode {
    limit_malloc_arenas();
    fluidrig::cli::run(std::env::args_os())
}

/// glibc gives each thread that allocates an arena of its own (up to 8 per core) and
/// keeps the blocks freed there for that arena: the worker threads' transient arrays
/// then raise the peak memory. Measured on the 1M-particle dam break (`fluidrig bench
/// speed --sizes 1000000 --steps 10`): 388-398 B per fluid particle on 2 threads
/// against 334 on one; 336 on 2 threads with one arena, at the same speed. A
/// `MALLOC_ARENA_MAX` in the environment is left to rule.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn limit_malloc_arenas() {
    if std::env::var_os("MALLOC_ARENA_MAX").is_none() {
        // SAFETY: mallopt only sets a parameter of the allocator, before any thread
        // of this process has started.
        unsafe { libc::mallopt(libc::M_ARENA_MAX, 1) };
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn limit_malloc_arenas() {}
