//! Links hypre for the `mpi` feature; without it this script does nothing (the default build
//! needs no system library).
//!
//! With the feature: hypre's headers and library are found (pkg-config `hypre` where it is
//! shipped, else Debian's `libhypre-dev` paths), and a small C program compiled against the
//! headers prints `sizeof(HYPRE_Int)`, `sizeof(HYPRE_BigInt)`, `sizeof(HYPRE_Real)` and the
//! release: they reach the crate as `ISPH_HYPRE_*` compile-time variables, which a unit test of
//! `linalg::hypre::ffi` compares with the types the hand-written declarations use.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_MPI").is_none() {
        return;
    }
    let hypre = find_hypre();
    println!("cargo:rustc-link-search=native={}", hypre.lib_dir.display());
    println!("cargo:rustc-link-lib=dylib=HYPRE");
    let sizes = probe_sizes(&hypre);
    for (name, value) in ["INT_BYTES", "BIGINT_BYTES", "REAL_BYTES", "RELEASE"]
        .iter()
        .zip(sizes.split_whitespace())
    {
        println!("cargo:rustc-env=ISPH_HYPRE_{name}={value}");
    }
}

/// Where hypre's headers and library are.
struct Hypre {
    include_dir: PathBuf,
    lib_dir: PathBuf,
}

fn find_hypre() -> Hypre {
    if let Some(found) = pkg_config_hypre() {
        return found;
    }
    // Debian's libhypre-dev ships no .pc file: its headers in /usr/include/hypre, the library
    // in the multiarch directory
    let include_dir = PathBuf::from("/usr/include/hypre");
    let lib_dir = ["/usr/lib/x86_64-linux-gnu", "/usr/lib64", "/usr/lib"]
        .iter()
        .map(PathBuf::from)
        .find(|d| d.join("libHYPRE.so").exists());
    match (include_dir.join("HYPRE_utilities.h").exists(), lib_dir) {
        (true, Some(lib_dir)) => Hypre {
            include_dir,
            lib_dir,
        },
        _ => fail("hypre not found (HYPRE_utilities.h, libHYPRE.so): apt-get install libhypre-dev"),
    }
}

fn pkg_config_hypre() -> Option<Hypre> {
    let flag = |f: &str| output("pkg-config", &[f, "hypre"]);
    let include = flag("--variable=includedir")?;
    let lib = flag("--variable=libdir")?;
    let include_dir = [Path::new(&include).join("hypre"), PathBuf::from(&include)]
        .into_iter()
        .find(|d| d.join("HYPRE_utilities.h").exists())?;
    Some(Hypre {
        include_dir,
        lib_dir: PathBuf::from(lib),
    })
}

/// The sizes and release hypre's headers declare, as `int bigint real release`.
fn probe_sizes(hypre: &Hypre) -> String {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let source = out.join("hypre_sizes.c");
    let program = out.join("hypre_sizes");
    std::fs::write(
        &source,
        "#include <stdio.h>\n#include \"HYPRE_utilities.h\"\n\
         int main(void) { printf(\"%zu %zu %zu %s\\n\", sizeof(HYPRE_Int), \
         sizeof(HYPRE_BigInt), sizeof(HYPRE_Real), HYPRE_RELEASE_VERSION); return 0; }\n",
    )
    .unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", source.display())));
    let mut args = vec![
        format!("-I{}", hypre.include_dir.display()),
        source.display().to_string(),
        "-o".into(),
        program.display().to_string(),
    ];
    // HYPRE_utilities.h includes mpi.h
    let mpi_flags = output("pkg-config", &["--cflags", "mpi"])
        .or_else(|| output("mpicc", &["--showme:compile"]))
        .unwrap_or_default();
    args.extend(mpi_flags.split_whitespace().map(String::from));
    let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&compiler).args(&args).status();
    if !matches!(status, Ok(s) if s.success()) {
        fail(&format!(
            "`{compiler} {}` failed: {status:?}",
            args.join(" ")
        ));
    }
    output(&program.display().to_string(), &[])
        .unwrap_or_else(|| fail("the hypre size probe did not run"))
}

/// Standard output of a command that succeeded, trimmed.
fn output(command: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(command).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn fail(message: &str) -> ! {
    eprintln!("isph build (feature mpi): {message}");
    std::process::exit(1);
}
