//! Energy (being written).
