//! `ROBODYN_PORTABLE=1` in the environment sends every call to the portable path for the whole
//! process: this test runs itself again as a child process with the variable set.

use robodyn::dispatch::{Arith, Fused, Path, Portable, active_path, dispatch, fused_available};

const CHILD: &str = "ROBODYN_PORTABLE";

fn probe<K: Arith>() -> f64 {
    K::mul_add(
        std::hint::black_box(1.0 + f64::EPSILON),
        1.0 - f64::EPSILON,
        -1.0,
    )
}

#[test]
fn the_environment_variable_forces_the_portable_path() {
    let runtime_choice = cfg!(all(
        target_arch = "x86_64",
        not(all(target_feature = "avx2", target_feature = "fma"))
    ));
    if std::env::var_os(CHILD).is_some() {
        if runtime_choice {
            assert!(!fused_available());
            assert_eq!(active_path(), Path::Portable);
            let got = dispatch(probe::<Portable>, probe::<Fused>);
            assert_eq!(got.to_bits(), probe::<Portable>().to_bits());
        }
        println!("child checked");
        return;
    }
    let exe = std::env::current_exe().expect("the test binary");
    let out = std::process::Command::new(exe)
        .args([
            "the_environment_variable_forces_the_portable_path",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, "1")
        .output()
        .expect("runs the child");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "child failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("child checked"), "{stdout}");
}
