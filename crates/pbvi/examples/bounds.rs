//! Prints the MDP, QMDP and fast informed bounds at b₀ of a `.pomdp` file
//! and how long each took.
fn main() {
    let path = std::env::args().nth(1).expect("usage: bounds FILE");
    let model = pomdp_model::load(&path).unwrap();
    let params = pbvi::BoundsParams::default();
    let start = std::time::Instant::now();
    let (mdp, mdp_info) = pbvi::bounds::mdp_q(&model, &params).unwrap();
    let mdp_seconds = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let (fib, fib_info) = pbvi::bounds::fast_informed_q(&model, &params).unwrap();
    let fib_seconds = start.elapsed().as_secs_f64();
    let b0 = model.initial_belief();
    println!(
        "MDP {:.6}  QMDP {:.6}  ({} sweeps, {mdp_seconds:.3} s)",
        mdp.fully_observed_value(b0),
        mdp.value(b0),
        mdp_info.iterations
    );
    println!(
        "FIB {:.6}  ({} sweeps, {fib_seconds:.3} s)",
        fib.value(b0),
        fib_info.iterations
    );
}
