//! Every model in models/ compiles; insta snapshots of the `text` listing of each, so a
//! reviewer sees every change to the generated matrices; the JSON export of each reads back.

mod common;

use common::*;
use std::path::PathBuf;

fn compile(path: &PathBuf) -> (compiler::Compiled, String) {
    compile_with(path, false)
}

fn compile_with(path: &PathBuf, tighten: bool) -> (compiler::Compiled, String) {
    let src = std::fs::read_to_string(path).unwrap();
    let file = format!("models/{}", path.file_name().unwrap().to_string_lossy());
    let opts = compiler::Options {
        params: params_of(path),
        tighten,
        ..Default::default()
    };
    let c = compile_ok(&src, &file, &opts);
    let w = dsl::diagnostic::render(&c.warnings, &file, &src, false);
    (c, w)
}

#[test]
fn every_model_compiles_and_its_listing_is_snapshotted() {
    let files = model_files();
    assert!(files.len() >= 10, "models/ has {} files", files.len());
    for path in files {
        let (c, warnings) = compile(&path);
        c.mld.check_shapes().unwrap();
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let listing = compiler::export::text::to_text(&c.mld);
        let body = if warnings.trim().is_empty() {
            listing
        } else {
            format!("{listing}\nwarnings:\n{warnings}")
        };
        insta::with_settings!({ snapshot_path => "snapshots", prepend_module_to_snapshot => false }, {
            insta::assert_snapshot!(format!("listing_{stem}"), body);
        });
        // the JSON export of every model reads back to the same matrices
        let back =
            compiler::export::json::from_json(&compiler::export::json::to_json(&c.mld)).unwrap();
        assert_eq!(back.E2, c.mld.E2, "{stem}");
        assert_eq!(back.A, c.mld.A, "{stem}");
    }
}

/// Octave (when installed) loads the `.m` export of every model with the right sizes.
#[test]
fn octave_loads_every_model() {
    let Some(octave) = std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join("octave"))
            .find(|p| p.is_file())
    }) else {
        eprintln!("octave not installed: skipped");
        return;
    };
    let dir = std::env::temp_dir().join(format!("hysc-octave-models-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut script = String::new();
    let mut want = Vec::new();
    for path in model_files() {
        let (c, _) = compile(&path);
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let fname = format!("mld_{stem}");
        std::fs::write(
            dir.join(format!("{fname}.m")),
            compiler::export::matlab::to_matlab(&c.mld),
        )
        .unwrap();
        script.push_str(&format!(
            "{fname}; printf('%d %d %d %d %d %d %d\\n', size(S.A,1), size(S.B1,2), size(S.C,1), size(S.E2,1), size(S.E2,2), size(S.E3,2), numel(S.rows.text));\n"
        ));
        let m = &c.mld;
        want.push(format!(
            "{} {} {} {} {} {} {}",
            m.nx, m.nu, m.ny, m.ne, m.nd, m.nz, m.ne
        ));
    }
    std::fs::write(dir.join("run_all.m"), script).unwrap();
    let out = std::process::Command::new(octave)
        .args(["--no-gui", "--quiet", "--no-window-system", "run_all.m"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(got, want);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--tighten` on every model: the LP never widens a big-M, some model gets tighter ones, and
/// the tightened MLD still passes `check` (same behaviour as the model).
#[test]
fn tightened_models_still_pass_check() {
    // (sites tightened, the check's failure report) per model
    let per_model = par_map(&model_files(), |path| {
        let (c, _) = compile_with(path, true);
        let rep = c.tighten.as_ref().expect("a tighten report");
        eprintln!(
            "{}: {} of {} sites tightened",
            path.display(),
            rep.entries.iter().filter(|e| e.after != e.before).count(),
            rep.entries.len()
        );
        assert_eq!(rep.entries.len(), c.big_m.len());
        let mut tightened = 0;
        for e in &rep.entries {
            assert!(
                e.after.lo >= e.before.lo && e.after.hi <= e.before.hi,
                "{e:?}"
            );
            if e.after != e.before {
                tightened += 1;
            }
        }
        let r = compiler::check::check(
            &c.model,
            &c.mld,
            &compiler::check::CheckOptions {
                samples: 40,
                ..Default::default()
            },
        );
        let failure = (!r.passed()).then(|| format!("{}:\n{}", path.display(), r.to_text()));
        (tightened, failure)
    });
    let tightened: usize = per_model.iter().map(|p| p.0).sum();
    let failures: Vec<String> = per_model.into_iter().filter_map(|p| p.1).collect();
    let total: usize = model_files().len();
    eprintln!("tighten: {tightened} big-M sites tightened over {total} models");
    assert!(tightened > 0, "no big-M was tightened in any model");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
