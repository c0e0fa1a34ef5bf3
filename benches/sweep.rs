//! `cargo bench`: the solver's throughput, CPU (one thread, all threads, f64 and f32 lanes, scalar) and
//! GPU, as the batch grows, time and peak memory against ride length, and a whole 16 × 60 s
//! run phase by phase. The same measurement as `ridesweep bench` (which takes options).

fn main() {
    // Cargo passes `--bench`; any other argument is ignored here.
    let sizes = [1, 64, 1024];
    // Ride length from 1 minute to 1 hour at 180 km/h: time linear, peak memory flat.
    let lengths_s = [60.0, 600.0, 3600.0];
    match ridesweep::sweep::bench::bench(&sizes, 2.0, &lengths_s, 60.0, false, 1024, &[], None) {
        Ok(report) => print!("{}", report.table()),
        Err(e) => {
            eprintln!("bench: {e}");
            std::process::exit(2);
        }
    }
}
