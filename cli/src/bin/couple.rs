fn main() -> std::process::ExitCode {
    drumvib_cli::couple_main()
}
