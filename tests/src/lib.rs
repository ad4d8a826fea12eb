//! Verification support: the independent physics reference and test utilities.
