//! Runs Perseus on a `.pomdp` file and prints the anytime table.
fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: perseus FILE [iterations]");
    let iterations = std::env::args().nth(2).map_or(100, |s| s.parse().unwrap());
    let model = pomdp_model::load(&path).unwrap();
    let params = pbvi::PerseusParams {
        max_iterations: iterations,
        ..Default::default()
    };
    let (_, info) = pbvi::solve_with_progress(&model, &params, |r| {
        println!(
            "{:>4} {:>8.3}s {:>8} {:>6} {:>6} {:>12.5} {:>12.5} {:>10.5}",
            r.iteration,
            r.seconds,
            r.lower_backups + r.upper_backups,
            r.n_alpha,
            r.n_upper_points,
            r.lower,
            r.upper,
            r.gap()
        )
    })
    .unwrap();
    println!("stop: {}", info.stop);
}
