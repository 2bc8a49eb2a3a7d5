//! Progress reporting from long library work, without the library knowing
//! how (or whether) it is shown: the command layer supplies an observer
//! (a progress bar), tests and benches pass [`Silent`].

/// Receives progress of one piece of long work.
pub trait Progress {
    /// Work of `total` steps begins.
    fn start(&self, _total: u64, _label: &str) {}
    /// `steps` more steps are done.
    fn advance(&self, _steps: u64) {}
    /// A short status (e.g. the current seed or block MSE).
    fn message(&self, _text: &str) {}
    /// The work is over (successfully or not).
    fn finish(&self) {}
}

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {}
