//! `cargo bench`: the solver's throughput, CPU (one thread, all threads) and GPU, as the
//! batch grows. The same measurement as `ridesweep bench` (which takes options).

fn main() {
    // Cargo passes `--bench`; any other argument is ignored here.
    let sizes = [1, 64, 1024];
    match ridesweep::sweep::bench::bench(&sizes, 2.0, false, 1024, None) {
        Ok(report) => print!("{}", report.table()),
        Err(e) => {
            eprintln!("bench: {e}");
            std::process::exit(2);
        }
    }
}
