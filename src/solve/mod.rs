//! The central-difference solver: shared layouts, the CPU twin and the GPU host, and the
//! chunk loop that drives either.

pub mod cpu;
pub mod driver;
pub mod gpu;
pub mod layout;
pub mod prepare;
pub mod real;

#[cfg(test)]
mod tests;
