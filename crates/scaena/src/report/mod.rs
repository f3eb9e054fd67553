//! Outputs for people and programs: the results JSON (one module holds its
//! wire types) and the reproduction report.

pub mod doc;
pub mod reproduce;
pub mod results;
