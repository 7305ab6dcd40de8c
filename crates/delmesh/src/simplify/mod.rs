//! temporary
pub mod bound;
pub mod cost;
pub mod layout;
pub mod patch;
pub mod queue;
