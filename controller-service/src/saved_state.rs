//! The one state-save mechanism of every controller, shared with the plants: [`SavedState`],
//! what [`crate::LoopController::save_state`] writes and `restore_state` reads. It lives in the
//! pure core (`shared_types::saved_state`) so that plants use the very same encoding; this
//! module re-exports it under its old path.

pub use shared_types::saved_state::*;
