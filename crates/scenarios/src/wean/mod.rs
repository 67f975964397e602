//! The Wean Hall experiments of sections 5 and 7: belief compression on the
//! 799-state map (Figure 12) and policies on the corridor (Figures 16, 17).

mod settings;

pub use settings::{WeanCompression, WeanExperiment, WeanPolicy, WeanQuick};
