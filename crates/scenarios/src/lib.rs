//! The paper's problems — toy, Wean Hall, Longwood, people-finding — built
//! from configuration files, with their heuristic controllers and experiments.
