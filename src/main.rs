fn main() -> std::process::ExitCode {
    fluidrig::cli::run(std::env::args_os())
}
