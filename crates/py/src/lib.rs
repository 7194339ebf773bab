//! Python bindings of diffdrive (placeholder until the Python issue lands).
