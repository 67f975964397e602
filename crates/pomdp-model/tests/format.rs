//! The `.pomdp` reader: the grammar's forms and semantics, and one test per
//! class of malformed input (checking the error's line and message).

use std::io::Write;

use pomdp_model::format::{read_pomdp, read_pomdp_file, read_pomdp_str};
use pomdp_model::{ModelError, Pomdp};

const TIGER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/tiger.pomdp");

/// A preamble for three states, two actions and two observations.
const PRE: &str = "discount: 0.9\nvalues: reward\nstates: 3\nactions: a b\nobservations: 2\n";

fn parse(text: &str) -> Pomdp {
    read_pomdp_str(text).unwrap_or_else(|e| panic!("{e}\n--- input ---\n{text}"))
}

/// Parses `body` after [`PRE`] plus valid defaults (uniform O) and returns the model.
fn parse_body(body: &str) -> Pomdp {
    parse(&format!("{PRE}O: * uniform\n{body}"))
}

/// The (line, message) of the parse error `text` must give.
fn parse_error(text: &str) -> (usize, String) {
    match read_pomdp_str(text) {
        Err(ModelError::Parse {
            line,
            message,
            file,
            column,
        }) => {
            assert_eq!(file, "<input>");
            assert!(column >= 1);
            (line, message)
        }
        Err(other) => panic!("expected a parse error, got {other}"),
        Ok(_) => panic!("expected a parse error, the input parsed:\n{text}"),
    }
}

fn row(m: &Pomdp, t: bool, a: usize, s: usize) -> Vec<f64> {
    let mat = if t { m.transition(a) } else { m.observation(a) };
    (0..mat.n_cols()).map(|c| mat.get(s, c)).collect()
}

#[test]
fn tiger_fixture_is_the_classic_problem() {
    let m = read_pomdp_file(TIGER).unwrap();
    assert_eq!((m.n_states(), m.n_actions(), m.n_observations()), (2, 3, 2));
    assert_eq!(m.discount(), 0.95);
    assert_eq!(m.states().index_of("tiger-right"), Some(1));
    assert_eq!(m.actions().index_of("open-right"), Some(2));
    assert_eq!(m.initial_belief(), &[0.5, 0.5]);
    assert_eq!(row(&m, true, 0, 0), vec![1.0, 0.0]);
    assert_eq!(row(&m, true, 1, 1), vec![0.5, 0.5]);
    assert_eq!(row(&m, false, 0, 0), vec![0.85, 0.15]);
    assert_eq!(row(&m, false, 0, 1), vec![0.15, 0.85]);
    assert_eq!(row(&m, false, 2, 0), vec![0.5, 0.5]);
    let rewards: Vec<f64> = (0..2)
        .flat_map(|s| (0..3).map(move |a| (s, a)))
        .map(|(s, a)| m.reward(s, a))
        .collect();
    assert_eq!(rewards, vec![-1.0, -100.0, 10.0, -1.0, 10.0, -100.0]);
    assert!(m.resets(0, 1) && m.resets(1, 2) && !m.resets(0, 0));
}

#[test]
fn wildcards_rows_matrices_and_later_statements_override() {
    let m = parse_body(
        "T: * : * : 0 1.0\n\
         T: a : 1 uniform\n\
         T: a : 1 : 2 0.0\n\
         T: a : 1 : 0 0.6666666666666667\n\
         T: b identity\n\
         T: b : 2\n0 0.25 0.75\n\
         T: a : 2 reset\n",
    );
    assert_eq!(row(&m, true, 0, 0), vec![1.0, 0.0, 0.0]);
    assert_eq!(
        row(&m, true, 0, 1),
        vec![0.6666666666666667, 1.0 / 3.0, 0.0]
    );
    assert_eq!(row(&m, true, 1, 1), vec![0.0, 1.0, 0.0]);
    assert_eq!(row(&m, true, 1, 2), vec![0.0, 0.25, 0.75]);
    assert_eq!(row(&m, true, 0, 2), vec![1.0 / 3.0; 3]);
    assert!(m.resets(2, 0) && !m.resets(2, 1));
    assert_eq!(row(&m, false, 1, 2), vec![0.5, 0.5]);
}

#[test]
fn whole_matrices_observation_rows_and_number_syntaxes() {
    let m = parse(&format!(
        "{PRE}T: a\n1 0 0\n0 1. 0\n0 0 1e0\nT: b uniform\n\
         O: a\n.5 0.5\n1 0\n0 1\nO: b : * 0.25 7.5E-1\nO: b : 1 : 0 1\nO: b : 1 : 1 0\n"
    ));
    assert_eq!(row(&m, true, 0, 1), vec![0.0, 1.0, 0.0]);
    assert_eq!(row(&m, true, 1, 0), vec![1.0 / 3.0; 3]);
    assert_eq!(row(&m, false, 0, 0), vec![0.5, 0.5]);
    assert_eq!(row(&m, false, 0, 2), vec![0.0, 1.0]);
    assert_eq!(row(&m, false, 1, 0), vec![0.25, 0.75]);
    assert_eq!(row(&m, false, 1, 1), vec![1.0, 0.0]);
}

#[test]
fn the_last_matching_reward_statement_wins_wildcards_included() {
    let base = "T: * identity\n";
    let m = parse_body(&format!(
        "{base}R: b : * : * : * -10\nR: b : 0 : * : * 10\n"
    ));
    assert_eq!(
        (m.reward(0, 1), m.reward(1, 1), m.reward(2, 1)),
        (10.0, -10.0, -10.0)
    );
    assert_eq!(m.reward(0, 0), 0.0);
    let m = parse_body(&format!(
        "{base}R: b : 0 : * : * 10\nR: b : * : * : * -10\n"
    ));
    assert_eq!((m.reward(0, 1), m.reward(1, 1)), (-10.0, -10.0));
    let m = parse_body(&format!(
        "{base}R: * : 1 : * : * 4\nR: a : * : * : * - 1\nR: * : * : * : * +2\nR: a : 2 : * : * 3\n"
    ));
    assert_eq!(
        (
            m.reward(1, 0),
            m.reward(1, 1),
            m.reward(2, 0),
            m.reward(2, 1)
        ),
        (2.0, 2.0, 3.0, 2.0)
    );
}

#[test]
fn rewards_on_next_state_and_observation_are_expectations() {
    // From state 0 under a: s' = 1 or 2 with 0.5 each; O(a) is uniform over 2 observations.
    let m = parse_body(
        "T: * identity\nT: a : 0\n0 0.5 0.5\n\
         R: a : 0 : * : * 1\n\
         R: a : 0 : 2 : 1 9\n\
         R: a : 1 : 1\n4 8\n\
         R: b : 2\n1 1\n2 2\n3 5\n",
    );
    // r = 1 except (s'=2, o=1) where it is 9: 0.75 * 1 + 0.25 * 9 = 3.
    assert!((m.reward(0, 0) - 3.0).abs() < 1e-15, "{}", m.reward(0, 0));
    // Per-observation row: s' = 1 surely, o uniform: (4 + 8) / 2.
    assert_eq!(m.reward(1, 0), 6.0);
    // Matrix form over (s', o): b keeps state 2, so the row for s' = 2: (3 + 5) / 2.
    assert_eq!(m.reward(2, 1), 4.0);
}

#[test]
fn costs_are_negated_into_rewards() {
    let m = parse(
        "discount: 1\nvalues: cost\nstates: 2\nactions: 1\nobservations: 1\n\
         T: 0 identity\nO: 0 uniform\nR: 0 : 0 : * : * 5\nR: 0 : 1 : * : * -2\n",
    );
    assert_eq!((m.reward(0, 0), m.reward(1, 0)), (-5.0, 2.0));
    assert_eq!(m.discount(), 1.0);
}

#[test]
fn every_form_of_start() {
    let body = "T: * identity\nO: * uniform\n";
    let named = "discount: 0.5\nvalues: reward\nstates: x y z w\nactions: 1\nobservations: 1\n";
    let start = |line: &str| {
        parse(&format!("{named}{line}\n{body}"))
            .initial_belief()
            .to_vec()
    };
    assert_eq!(start(""), vec![0.25; 4]);
    assert_eq!(start("start: uniform"), vec![0.25; 4]);
    assert_eq!(start("start: 0.1 0.2 0.3 0.4"), vec![0.1, 0.2, 0.3, 0.4]);
    assert_eq!(start("start: z"), vec![0.0, 0.0, 1.0, 0.0]);
    assert_eq!(start("start include: x 3"), vec![0.5, 0.0, 0.0, 0.5]);
    assert_eq!(
        start("start exclude: y"),
        vec![1.0 / 3.0, 0.0, 1.0 / 3.0, 1.0 / 3.0]
    );
    let (line, msg) = parse_error(&format!("{named}\nstart: 0.1 0.2 0.3 0.3\n{body}"));
    assert_eq!(line, 7);
    assert!(msg.contains("sums to 0.9"), "{msg}");
}

#[test]
fn a_file_without_observations_is_an_mdp() {
    let m = parse(
        "discount: 0.9\nvalues: reward\nstates: 2\nactions: go\n\
         T: go\n0 1\n1 0\nR: go\n0 3\n7 0\n",
    );
    assert_eq!(m.n_observations(), 1);
    assert_eq!((m.reward(0, 0), m.reward(1, 0)), (3.0, 7.0));
    let (line, msg) =
        parse_error("discount: 0.9\nvalues: reward\nstates: 2\nactions: 1\nO: 0 uniform\n");
    assert_eq!(line, 5);
    assert!(msg.contains("observations:"), "{msg}");
}

#[test]
fn gzip_input_is_recognised_by_its_magic_bytes() {
    let text = std::fs::read(TIGER).unwrap();
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&text).unwrap();
    let bytes = gz.finish().unwrap();
    let from_gz = read_pomdp(&bytes[..], "tiger.pomdp.gz").unwrap();
    assert_eq!(from_gz, read_pomdp_file(TIGER).unwrap());
}

// ---- one test per class of malformed input ----

const TIGERISH: &str = "discount: 0.95\nvalues: reward\nstates: tiger-left tiger-right\n\
                        actions: listen open\nobservations: hl hr\n";

#[test]
fn unknown_keyword() {
    let (line, msg) = parse_error(&format!("{TIGERISH}T: listen identity\n\nE: tiger-left\n"));
    assert_eq!(line, 8);
    assert!(
        msg.contains("unknown keyword 'E'") && msg.contains("expected"),
        "{msg}"
    );
}

#[test]
fn wrong_count_of_numbers_in_a_row() {
    let (line, msg) = parse_error(&format!("{TIGERISH}O: listen\n0.85 0.15\n0.15 0.85 0.0\n"));
    assert_eq!(line, 8);
    assert!(
        msg.contains("too many numbers") && msg.contains("takes exactly 4"),
        "{msg}"
    );
    let (line, msg) = parse_error(&format!(
        "{TIGERISH}T: listen : tiger-left\n1.0\nT: open uniform\n"
    ));
    assert_eq!(line, 8);
    assert!(
        msg.contains("expected a number but found the keyword 'T'")
            && msg.contains("takes 2 numbers, 1 given"),
        "{msg}"
    );
}

#[test]
fn index_out_of_range() {
    let (line, msg) = parse_error(&format!("{TIGERISH}T: listen identity\nT: 0 : 2 : 0 1.0\n"));
    assert_eq!(line, 7);
    assert!(
        msg.contains("state index 2 is out of range") && msg.contains("2 states"),
        "{msg}"
    );
}

#[test]
fn name_not_declared() {
    let (line, msg) = parse_error(&format!("{TIGERISH}\n\nT: listen : tiger-middle uniform\n"));
    assert_eq!(line, 8);
    assert!(
        msg.contains("state 'tiger-middle' is not declared"),
        "{msg}"
    );
    let (line, msg) = parse_error(&format!("{PRE}T: c uniform\n"));
    assert_eq!(line, 6);
    assert!(msg.contains("action 'c' is not declared"), "{msg}");
}

#[test]
fn row_not_summing_to_one_names_action_row_and_sum() {
    let text = format!("{TIGERISH}T: * identity\nT: listen : tiger-right\n0.5 0.4\nO: * uniform\n");
    let (line, msg) = parse_error(&text);
    assert_eq!(line, 7);
    assert!(
        msg.contains("action 0 (listen)")
            && msg.contains("state 1 (tiger-right)")
            && msg.contains("sums to 0.9"),
        "{msg}"
    );
    // A row no statement sets sums to 0; the error points at the end of the file.
    let (line, msg) = parse_error(&format!("{TIGERISH}T: * identity\nO: listen uniform\n"));
    assert_eq!(line, 8);
    assert!(
        msg.contains("observation row for action 1 (open)") && msg.contains("sums to 0"),
        "{msg}"
    );
}

#[test]
fn truncated_file() {
    let (line, msg) = parse_error(&format!("{TIGERISH}T: listen identity\nO: listen :"));
    assert_eq!(line, 7);
    assert!(
        msg.contains("expected a state") && msg.contains("end of the file"),
        "{msg}"
    );
    let (line, msg) = parse_error(&format!("{TIGERISH}O: listen\n0.85 0.15\n0.15"));
    assert_eq!(line, 8);
    assert!(
        msg.contains("found the end of the file") && msg.contains("takes 4 numbers, 3 given"),
        "{msg}"
    );
    let (line, msg) = parse_error("discount: 0.95\nvalues: reward\nstates: 2\n");
    assert_eq!(line, 4);
    assert!(msg.contains("'actions:'"), "{msg}");
}

#[test]
fn non_number() {
    let (line, msg) = parse_error(&format!("{TIGERISH}O: listen\n0.85 0.15\n0.15 high\n"));
    assert_eq!(line, 8);
    assert!(
        msg.contains("expected a number but found the name 'high'"),
        "{msg}"
    );
    let (line, msg) = parse_error(&format!("{TIGERISH}T: listen : 0 : 0 0.5x\n"));
    assert_eq!(line, 6);
    assert!(msg.contains("malformed number '0.5x'"), "{msg}");
    let (line, msg) = parse_error(&format!("{TIGERISH}T: listen : 0 : 0 -1\n"));
    assert_eq!(line, 6);
    assert!(msg.contains("probabilities are unsigned"), "{msg}");
    let (line, msg) = parse_error("discount: high\n");
    assert_eq!(line, 1);
    assert!(msg.contains("expected a number for the discount"), "{msg}");
}

#[test]
fn declarations_in_the_wrong_place_or_twice() {
    let (line, msg) = parse_error(&format!("{TIGERISH}T: listen identity\nstates: 3\n"));
    assert_eq!(line, 7);
    assert!(msg.contains("'states' must come before"), "{msg}");
    let (line, msg) = parse_error("discount: 0.9\ndiscount: 0.8\n");
    assert_eq!(line, 2);
    assert!(msg.contains("declared twice"), "{msg}");
    let (line, msg) = parse_error("discount: 1.5\n");
    assert_eq!(line, 1);
    assert!(msg.contains("outside [0, 1]"), "{msg}");
}

#[test]
fn absurd_declared_sizes_are_errors_not_aborts() {
    let (line, msg) = parse_error(
        "discount: 0.9\nvalues: reward\nstates: 4000000000\nactions: 3\nT: 0 uniform\n",
    );
    assert_eq!(line, 5);
    assert!(
        msg.contains("4000000000 states x 3 actions") && msg.contains("would need about 1.6 TiB"),
        "{msg}"
    );
    let (line, msg) = parse_error("discount: 0.9\nvalues: reward\nstates: 99999999999\n");
    assert_eq!(line, 3);
    assert!(msg.contains("between 1 and"), "{msg}");
}

/// One random `R: a : s : s' : o v` statement: `None` is `*`.
type RandomReward = (
    Option<usize>,
    Option<usize>,
    Option<usize>,
    Option<usize>,
    i32,
);

fn position(p: Option<usize>) -> String {
    p.map_or("*".to_string(), |i| i.to_string())
}

proptest::proptest! {
    /// The reduction to R(s,a) equals a brute-force oracle: for every
    /// (a, s, s', o) the last matching statement decides, then average over
    /// the uniform T and O.
    #[test]
    fn reward_reduction_matches_a_brute_force_oracle(
        statements in proptest::collection::vec(
            (
                proptest::option::of(0usize..3),
                proptest::option::of(0usize..4),
                proptest::option::of(0usize..4),
                proptest::option::of(0usize..2),
                -20i32..20,
            ),
            0..25,
        )
    ) {
        let (na, ns, nz) = (3, 4, 2);
        let mut text = format!(
            "discount: 0.9\nvalues: reward\nstates: {ns}\nactions: {na}\nobservations: {nz}\nT: * uniform\nO: * uniform\n"
        );
        for &(a, s, n, o, v) in &statements {
            text += &format!("R: {} : {} : {} : {} {v}\n", position(a), position(s), position(n), position(o));
        }
        let m = parse(&text);
        let matches = |p: Option<usize>, i: usize| p.is_none_or(|j| j == i);
        let decide = |a: usize, s: usize, n: usize, o: usize| -> f64 {
            statements
                .iter()
                .rev()
                .find(|st: &&RandomReward| matches(st.0, a) && matches(st.1, s) && matches(st.2, n) && matches(st.3, o))
                .map_or(0.0, |st| f64::from(st.4))
        };
        for a in 0..na {
            for s in 0..ns {
                let values: Vec<f64> = (0..ns).flat_map(|n| (0..nz).map(move |o| (n, o))).map(|(n, o)| decide(a, s, n, o)).collect();
                let want = values.iter().sum::<f64>() / (ns * nz) as f64;
                proptest::prop_assert!((m.reward(s, a) - want).abs() < 1e-12, "R({}, {}) = {} want {}", s, a, m.reward(s, a), want);
            }
        }
    }
}
