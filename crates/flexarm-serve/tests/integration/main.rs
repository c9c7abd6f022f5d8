//! The integration tests of flexarm-serve, one module per topic: the JSON API through the
//! router (no socket), and the page in a real browser (`browser`, Chromium over WebDriver).

mod api;
mod browser;
mod teach;
