fn main() -> std::process::ExitCode {
    drumvib_cli::fem_main()
}
