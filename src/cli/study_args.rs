//! The arguments of `isph study k-scan` and `isph study convergence`.

use std::path::PathBuf;

/// Options shared by both studies.
#[derive(clap::Args)]
pub struct StudyCommon {
    /// The case file (TOML); it must have an exact solution.
    pub case: PathBuf,
    /// Output folder (default: out/<study>-<case name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a case key, as in `isph run` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Projection schemes, comma-separated: pmiii,pmii (default: the case's).
    #[arg(long)]
    pub scheme: Option<String>,
    /// Particle motions, comma-separated: lagrangian,frozen (default: the case's).
    #[arg(long)]
    pub motion: Option<String>,
    /// The error measured: velocity (RMS of |u - u_exact|) or pressure (means removed).
    #[arg(long, default_value = "velocity")]
    pub metric: String,
}

#[derive(clap::Subcommand)]
pub enum StudyKind {
    /// Error against k = h/dx for several N: kscan.csv, kscan.png, minima printed per N.
    KScan {
        #[command(flatten)]
        common: StudyCommon,
        /// k values: START:STOP:STEP (inclusive) or a comma list.
        #[arg(long, default_value = "1.0:3.0:0.02")]
        k: String,
        /// Resolutions N, comma-separated.
        #[arg(long, default_value = "10,20,40")]
        n: String,
    },
    /// Error and observed order against dx for several k: convergence.csv, convergence.png, order.png.
    Convergence {
        #[command(flatten)]
        common: StudyCommon,
        /// k values: a comma list (or START:STOP:STEP).
        #[arg(long, default_value = "1.2,1.52,2.0")]
        k: String,
        /// Resolutions N, comma-separated, coarse to fine.
        #[arg(long, default_value = "10,20,40,80,160")]
        n: String,
    },
}

impl StudyKind {
    /// The study's name (`kscan` or `convergence`: its files' and default folder's), its
    /// common options, `--k` and `--n`.
    pub fn parts(self) -> (&'static str, StudyCommon, String, String) {
        match self {
            StudyKind::KScan { common, k, n } => ("kscan", common, k, n),
            StudyKind::Convergence { common, k, n } => ("convergence", common, k, n),
        }
    }
}
