//! ridesweep's command line: parse, dispatch, report errors with a meaningful exit code.

fn main() {
    std::process::exit(ridesweep::cli::main());
}
