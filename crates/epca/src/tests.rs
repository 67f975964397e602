//! Crate-level tests of the fit (see tests/ for the public-API tests).
