//! Validation against analytic solutions (each test states its reference and tolerance).

mod dfig;
mod emt;
