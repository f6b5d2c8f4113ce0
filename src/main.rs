//! The `vibroimpact` command line: one subcommand per task, `--json` for one JSON document on
//! stdout, files written atomically, exit code 2 with a message on stderr for any error. The
//! commands live in the library's `cli` module (feature `cli`, `docs/architecture.md`).

fn main() -> std::process::ExitCode {
    vibroimpact::cli::main()
}
