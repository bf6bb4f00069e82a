//! The library's one error type.

use crate::geometry::vec2::Vec2;
use std::path::PathBuf;

/// Everything that can go wrong in isph, from a bad case file to a diverging run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A case file (or a `--set` override) has a missing, unknown, mistyped or non-physical key.
    #[error("{source_name}: key `{key}`: {message}")]
    Config {
        /// The file (or the `--set` flag) the bad value came from.
        source_name: String,
        /// The dotted key, e.g. `resolution.n`.
        key: String,
        /// What is wrong with it.
        message: String,
    },
    /// A case file that is not valid TOML.
    #[error("{source_name}: line {line}, column {column}: not valid TOML: {message}")]
    Syntax {
        /// The file.
        source_name: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the TOML parser says.
        message: String,
    },
    /// A command-line argument that is not a case key.
    #[error("argument `{flag}`: {message}")]
    Argument {
        /// The flag, e.g. `--set`.
        flag: String,
        /// What is wrong with it.
        message: String,
    },
    /// A case file could not be read.
    #[error("{}: cannot read the case file: {message}", path.display())]
    CaseFile {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A file could not be written.
    #[error("{}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A linear solve did not reach its tolerance.
    #[error(
        "step {step}: the {system} solve did not converge ({reason}): {iterations} iterations, \
         relative residual {residual:.3e} (tolerance {tolerance:.1e})"
    )]
    SolverDiverged {
        /// The time step (1-based) where it happened.
        step: usize,
        /// Which system: `viscous u_x`, `viscous u_y` or `pressure`.
        system: String,
        /// Iterations done.
        iterations: usize,
        /// Relative residual reached.
        residual: f64,
        /// Tolerance asked for.
        tolerance: f64,
        /// The method and why it stopped (`PCG stopped: iteration limit`).
        reason: String,
    },
    /// A NaN or infinity appeared in a field.
    #[error("step {step}: non-finite value in {quantity} at particle {particle}")]
    NonFinite {
        /// The time step (1-based) where it happened.
        step: usize,
        /// The field, e.g. `u*` or `phi`.
        quantity: String,
        /// The first offending particle.
        particle: usize,
    },
    /// A field grew beyond its case-file bound (the run diverges).
    #[error(
        "step {step}: {quantity} reached {value:.3e} at particle {particle}, beyond \
         solver.max_speed = {limit:e}: the run diverges"
    )]
    Diverged {
        /// The time step (1-based) where it happened.
        step: usize,
        /// The quantity.
        quantity: String,
        /// Its value.
        value: f64,
        /// The bound.
        limit: f64,
        /// The first offending particle.
        particle: usize,
    },
    /// The adaptive step fell below what the time `t` resolves: the run would not advance.
    #[error(
        "step {step}: the adaptive step dt = {dt:.3e} at t = {t:.6e} is below the resolution \
         of t ({resolution:.3e}): the run cannot reach t_end"
    )]
    StepTooSmall {
        /// The time step (1-based) where it happened.
        step: usize,
        /// The time.
        t: f64,
        /// The step.
        dt: f64,
        /// The smallest step allowed there.
        resolution: f64,
    },
    /// The implicit position update did not converge.
    #[error("step {step}: position update did not converge: {message}")]
    PositionDiverged {
        /// The time step (1-based) where it happened.
        step: usize,
        /// Details.
        message: String,
    },
    /// A validation command found a run's value missing or not finite (exit code 1).
    #[error("{run}: {message}")]
    Validation {
        /// The run folder or file compared.
        run: String,
        /// Which point, and what is wrong with it.
        message: String,
    },
    /// One run of a study failed.
    #[error("study run {job}")]
    Study {
        /// Which run (scheme, motion, N, k).
        job: String,
        /// Why.
        #[source]
        source: Box<Error>,
    },
    /// A case expression (forcing, exact solution) that gave a NaN or infinity during the run:
    /// the input is at fault, not the solver.
    #[error(
        "key `{key}` is not finite at t = {t:.6e}, (x, y) = ({:.6e}, {:.6e}): the case's \
         expression cannot be used there",
        x.x,
        x.y
    )]
    ExpressionNotFinite {
        /// The dotted key of the expression, e.g. `forcing.x`.
        key: String,
        /// The time it was evaluated at (dimensionless).
        t: f64,
        /// The position (dimensionless).
        x: Vec2,
    },
    /// A preconditioner could not be built.
    #[error("incomplete factorisation breakdown at row {row} (pivot {pivot:.3e})")]
    Breakdown {
        /// The row whose pivot was not positive.
        row: usize,
        /// The pivot.
        pivot: f64,
    },
    /// A hypre call failed (feature `mpi`): a bad argument, memory, or hypre's own error.
    #[error("hypre: {call} failed with code {code} ({description})")]
    Hypre {
        /// The function, e.g. `HYPRE_IJMatrixAssemble`.
        call: String,
        /// hypre's error code (a bit set).
        code: i32,
        /// Its bits in words.
        description: String,
    },
    /// A distributed system whose ranks disagree (feature `mpi`): row ranges that do not tile
    /// `0..n`, rows that are not CSR, columns out of range, vectors of the wrong length. Every
    /// rank returns it, the offending rank with the reason.
    #[error("distributed system: {message}")]
    Distributed {
        /// What is wrong, and on which rank.
        message: String,
    },
    /// MPI could not be initialised (feature `mpi`).
    #[error("MPI: {message}")]
    Mpi {
        /// Why.
        message: String,
    },
}

impl Error {
    /// True for errors caused by the user's input (exit code 2).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            Error::Config { .. }
                | Error::Syntax { .. }
                | Error::Argument { .. }
                | Error::CaseFile { .. }
                | Error::ExpressionNotFinite { .. }
        )
    }

    /// Shorthand for a configuration error.
    pub fn config(source_name: &str, key: &str, message: impl Into<String>) -> Self {
        Error::Config {
            source_name: source_name.to_string(),
            key: key.to_string(),
            message: message.into(),
        }
    }
}

/// The library's result type.
pub type Result<T> = std::result::Result<T, Error>;
