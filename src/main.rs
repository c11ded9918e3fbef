//! The `ambit` binary: the command line over every built-in actor kind.

fn main() -> std::process::ExitCode {
    ambit::main_with(ambit::registry())
}
