//! Shared helpers of the cross-backend tests.
