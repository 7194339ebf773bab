//! Integration tests of the public API, one module per model family.
