//! Bad input as a type of its own: whatever the layer that finds it, an [`InputError`]
//! makes the CLI exit with status 2 (the CLI alone maps error types to exit codes).

/// Bad input (a file, a flag, a parameter, a recording): exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// An error that exits with status 2 (bad input).
pub fn input_error(msg: impl Into<String>) -> anyhow::Error {
    InputError(msg.into()).into()
}
