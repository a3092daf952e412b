//! `sprung serve` over real sockets: a server on an ephemeral port of 127.0.0.1, clients
//! speaking WebSocket to it.
//!
//! One test binary for the crate; each module is a topic.

mod clients;
mod common;
mod controls;
mod errors;
