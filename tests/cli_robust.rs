//! The `lwa4` binary under hostile conditions: a full disk on stdout, a closed pipe, a
//! URDF nested 12000 deep, settings that would never end, Ctrl-C mid-run over an old
//! output directory, and two runs into one directory at once.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use lwa4::sim::{Metrics, Scenario};

fn lwa4() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lwa4"))
}

fn output(args: &[&str]) -> Output {
    lwa4().args(args).output().expect("the lwa4 binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh directory under cargo's per-target temporary directory.
fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lwa4-cli-robust").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Exit code `code` and exactly one line on stderr, starting with "error:", containing `what`.
#[track_caller]
fn assert_one_line(o: &Output, code: i32, what: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err:?}");
    assert!(err.starts_with("error:") && err.contains(what), "expected '{what}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `args` with stdout on /dev/full (every write fails with ENOSPC).
fn to_dev_full(args: &[&str]) -> Output {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").expect("/dev/full exists on Linux");
    lwa4().args(args).stdout(full).stderr(Stdio::piped()).output().unwrap()
}

#[test]
fn a_failed_write_to_stdout_is_an_error() {
    let dir = tmp("full");
    let out = dir.join("o");
    for args in [
        vec!["show", "free_motion"],
        vec!["show", "free_motion", "--toml"],
        vec!["urdf"],
        vec!["list"],
        vec![
            "run",
            "free_motion",
            "--duration",
            "0.05",
            "--no-plots",
            "--no-mcap",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ],
        vec!["run", "free_motion", "--duration", "0.05", "--no-plots", "--no-mcap", "--out", out.to_str().unwrap()],
    ] {
        assert_one_line(&to_dev_full(&args), 2, "cannot write to standard output");
    }
}

/// `lwa4 … | head -1`: a reader that has gone is no error (exit 0, nothing on stderr).
#[test]
fn a_closed_pipe_ends_quietly() {
    for args in [vec!["urdf"], vec!["show", "free_motion"], vec!["list"]] {
        let mut child = lwa4().args(&args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        // Read one byte, then close the pipe: the rest of the output meets EPIPE.
        let mut pipe = child.stdout.take().unwrap();
        let _ = pipe.read(&mut [0u8; 1]);
        drop(pipe);
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "{args:?}: {:?} {}", o.status, stderr(&o));
        assert!(o.stderr.is_empty(), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn a_deeply_nested_urdf_is_an_error_not_a_stack_overflow() {
    let dir = tmp("deep");
    let urdf = dir.join("deep.urdf");
    let deep = format!(
        "<robot name=\"r\"><link name=\"a\">{}{}</link></robot>",
        "<foo>".repeat(12000),
        "</foo>".repeat(12000)
    );
    std::fs::write(&urdf, deep).unwrap();
    let scenario = dir.join("deep.json");
    std::fs::write(
        &scenario,
        r#"{"name": "deep", "robot": {"type": "urdf", "path": "deep.urdf"}, "sim": {"duration": 0.1}}"#,
    )
    .unwrap();
    let o = output(&["run", scenario.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()]);
    assert_one_line(&o, 2, "nest more than 256");
}

#[test]
fn settings_that_would_never_end_are_rejected_at_once() {
    let dir = tmp("hang");
    for (name, sim, field) in [
        ("ulp", r#"{"integrator": "bs23", "max_step": 1e-300}"#, "sim.max_step"),
        ("small", r#"{"integrator": "bs23", "max_step": 1e-11}"#, "sim.max_step"),
        ("zoh", r#"{"integrator": "bs23", "control": {"type": "zoh", "period": 1e-11}}"#, "sim.control.period"),
    ] {
        let path = dir.join(format!("{name}.json"));
        std::fs::write(&path, format!(r#"{{"name": "{name}", "sim": {sim}}}"#)).unwrap();
        let started = Instant::now();
        assert_one_line(&output(&["run", path.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()]), 2, field);
        assert_one_line(&output(&["show", path.to_str().unwrap()]), 2, field);
        assert!(started.elapsed() < Duration::from_secs(20), "{name}: {:?}", started.elapsed());
    }
}

/// What a run directory holds, checked whole: metrics and scenario parse and belong to the
/// same run, the MCAP reads to its end, every PNG has its end chunk; returns the run's
/// simulated time.
fn check_run_dir(dir: &Path) -> f64 {
    let m: Metrics = serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    let s = Scenario::load(dir.join("scenario.json")).unwrap();
    assert!(
        (m.sim_time_s - s.sim.duration).abs() < 1e-9,
        "metrics of {} s, scenario of {} s",
        m.sim_time_s,
        s.sim.duration
    );
    let mcap = std::fs::read(dir.join("run.mcap")).unwrap();
    let mut messages = 0;
    for message in mcap::MessageStream::new(&mcap).unwrap() {
        message.expect("the MCAP reads to its end");
        messages += 1;
    }
    assert!(messages > 0);
    let mut pngs = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "png") {
            let b = std::fs::read(&p).unwrap();
            assert!(
                b.starts_with(b"\x89PNG") && b.ends_with(&[0xAE, 0x42, 0x60, 0x82]),
                "{} is truncated",
                p.display()
            );
            pngs += 1;
        }
    }
    assert!(pngs >= 5, "{pngs} plots");
    m.sim_time_s
}

/// Only the directory itself is left in `parent`: no temporary sibling.
#[track_caller]
fn assert_no_leftovers(parent: &Path) {
    let names: Vec<String> =
        std::fs::read_dir(parent).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert_eq!(names, ["o"], "leftovers beside the output directory");
}

/// Ctrl-C at points spread over a run and its saving, over the complete output of an older
/// run: exit 130 with one line and the old set intact, or (when the run had finished) the
/// new set whole; never a mix, never a truncated file, nothing left behind.
#[test]
fn ctrl_c_mid_run_leaves_the_old_set_or_the_new_set_whole() {
    let parent = tmp("sigint");
    let out = parent.join("o");
    let o = out.to_str().unwrap();
    let first = output(&["run", "free_motion", "--duration", "0.3", "--out", o]);
    assert!(first.status.success(), "{}", stderr(&first));
    assert_eq!(check_run_dir(&out), 0.3);
    let (mut interrupted, mut finished) = (0, 0);
    // A 20-s run takes ~0.6 s here and its saving ~1.3 s: the delays hit both.
    for delay_ms in [100, 400, 800, 1300, 2500] {
        let started = Instant::now();
        let mut child = lwa4()
            .args(["run", "free_motion", "--duration", "20", "--out", o])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let sent = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
        assert!(sent.success());
        let signalled = Instant::now();
        let mut err = String::new();
        child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
        let status = child.wait().unwrap();
        match status.code() {
            Some(130) => {
                interrupted += 1;
                assert_eq!(err.trim_end().lines().count(), 1, "{err}");
                assert!(err.starts_with("error: interrupted"), "{err}");
                // Stopped within a step, or after the file being written when it came.
                assert!(signalled.elapsed() < Duration::from_secs(1), "took {:?} to stop", signalled.elapsed());
            }
            Some(0) => finished += 1,
            other => panic!("after {delay_ms} ms: exit {other:?}, {err}"),
        }
        let t = check_run_dir(&out);
        assert!(t == 0.3 || t == 20.0, "{t}");
        if status.code() == Some(0) {
            assert_eq!(t, 20.0, "a finished run leaves its own set");
        }
        assert_no_leftovers(&parent);
        eprintln!(
            "Ctrl-C after {delay_ms} ms: exit {:?}, dir holds the {t}-s run ({:?} total)",
            status.code(),
            started.elapsed()
        );
    }
    assert!(interrupted >= 1, "no Ctrl-C came before the end of the run ({finished} finished)");
}

/// Two runs into one directory at once both succeed, and the directory then holds one of
/// them whole (the last to finish), readable to the end.
#[test]
fn two_concurrent_runs_into_one_directory_leave_one_whole_set() {
    let parent = tmp("concurrent");
    let out = parent.join("o");
    let o = out.to_str().unwrap();
    // Both started before either is waited for: they overlap.
    let spawn = |d: &str| {
        lwa4()
            .args(["run", "free_motion", "--duration", d, "--out", o])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    for _ in 0..3 {
        let (a, b) = (spawn("0.4"), spawn("0.5"));
        for c in [a, b] {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "{}", stderr(&o));
        }
        let t = check_run_dir(&out);
        assert!(t == 0.4 || t == 0.5, "{t}");
        assert_no_leftovers(&parent);
    }
}

/// A run whose recording (10⁷ samples, 7.8 GB) a memory limit refuses: one line, exit 2,
/// no abort (the limit is set with `ulimit -v` in the shell that starts it).
#[test]
fn a_recording_the_memory_limit_refuses_is_an_error_not_an_abort() {
    let dir = tmp("oom");
    let path = dir.join("big.json");
    std::fs::write(&path, r#"{"name": "big", "sim": {"duration": 1e9, "dt": 10, "record_interval": 100}}"#).unwrap();
    let script = format!(
        "ulimit -v 2000000 && exec '{}' run '{}' --out '{}'",
        env!("CARGO_BIN_EXE_lwa4"),
        path.display(),
        dir.join("o").display()
    );
    let o = Command::new("sh").args(["-c", &script]).output().unwrap();
    assert_one_line(&o, 2, "out of memory: the recording of 10000002 samples needs");
}
