//! Reads a `.pomdp` file (or `.pomdp.gz`, or a saved model), which validates
//! it (every row a distribution, the sizes consistent), prints its sizes,
//! writes it back as text and as a saved model, and checks that both read
//! back to the identical model.
//!
//! ```text
//! cargo run --release -p pomdp-model --example roundtrip -- fixtures/tiger.pomdp [out.pomdp]
//! ```

use std::error::Error;

use pomdp_model::{format, saved};

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let input = args
        .next()
        .ok_or("usage: roundtrip <model.pomdp> [copy.pomdp]")?;
    let model = pomdp_model::load(&input)?;
    let nnz: usize = (0..model.n_actions())
        .map(|a| model.transition(a).nnz())
        .sum();
    println!(
        "{input}: {} states, {} actions, {} observations, discount {}, {nnz} transition non-zeros",
        model.n_states(),
        model.n_actions(),
        model.n_observations(),
        model.discount()
    );

    let text = format::to_pomdp_string(&model)?;
    let bytes = saved::to_bytes(&model);
    assert_eq!(format::read_pomdp_str(&text)?, model, "text round trip");
    assert_eq!(
        saved::from_bytes(&bytes, "memory")?,
        model,
        "saved round trip"
    );
    println!(
        "round trips: text ({} bytes) and saved model ({} bytes) read back identical",
        text.len(),
        bytes.len()
    );
    if let Some(out) = args.next() {
        format::write_pomdp_file(&model, &out)?;
        println!("wrote {out}");
    }

    // A malformed model is an error naming the line and what is wrong.
    let broken = text.replacen("discount:", "discount: -", 1);
    match format::read_pomdp_str(&broken) {
        Err(e) => println!("a damaged copy is refused: {e}"),
        Ok(_) => return Err("a negative discount was accepted".into()),
    }
    Ok(())
}
