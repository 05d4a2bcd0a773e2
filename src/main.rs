fn main() -> std::process::ExitCode {
    rover_opt::cli::main()
}
