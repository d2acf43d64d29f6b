//! Cross-process tests for cldnav live in `tests/`; this library only locates the built binary.
