//! A small fluent runner in the style of just's `tests/test.rs`: a temporary directory per
//! test, files written into it, the binary run inside it, and assertions on the outcome.

use frfkit::C64;
use nalgebra::Matrix2;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::rc::Rc;

/// Repository root (fixtures live there).
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A test case: a working directory and a command line.
pub struct Test {
    tmp: Rc<tempfile::TempDir>,
    args: Vec<String>,
    env: Vec<(String, String)>,
    /// Address-space cap of the next runs in MiB (`ulimit -v`), if any.
    memory_mb: Option<u64>,
}

/// The longest a run may take before the test fails as a hang.
const HANG: std::time::Duration = std::time::Duration::from_secs(300);

/// The outcome of a run; it keeps the working directory alive.
pub struct Done {
    pub out: Output,
    pub dir: PathBuf,
    _tmp: Rc<tempfile::TempDir>,
}

impl Test {
    pub fn new() -> Self {
        Test {
            tmp: Rc::new(tempfile::tempdir().expect("temp dir")),
            args: Vec::new(),
            env: Vec::new(),
            memory_mb: None,
        }
    }

    /// Put a file into the working directory.
    pub fn write(&mut self, name: &str, content: impl AsRef<[u8]>) -> &mut Self {
        let p = self.path(name);
        if let Some(d) = p.parent() {
            fs::create_dir_all(d).unwrap();
        }
        fs::write(p, content).unwrap();
        self
    }

    /// Copy a fixture (path relative to `fixtures/`) into the working directory.
    pub fn fixture(&mut self, rel: &str, name: &str) -> &mut Self {
        let bytes = fs::read(repo().join("fixtures").join(rel)).expect("fixture exists");
        self.write(name, bytes)
    }

    /// Append a command line given as one string, split at whitespace (no quoting).
    pub fn cmd(&mut self, line: &str) -> &mut Self {
        self.args.extend(line.split_whitespace().map(str::to_string));
        self
    }

    /// Set an environment variable for every later run of this test.
    pub fn env(&mut self, key: &str, value: &str) -> &mut Self {
        self.env.push((key.to_string(), value.to_string()));
        self
    }

    pub fn args(&mut self, args: &[&str]) -> &mut Self {
        self.args.extend(args.iter().map(|s| s.to_string()));
        self
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.tmp.path().join(name)
    }

    /// The text of file `name` in the test directory.
    pub fn read_string(&self, name: &str) -> String {
        fs::read_to_string(self.path(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
    }
    /// A JSON file of the test directory.
    pub fn json(&self, name: &str) -> serde_json::Value {
        let text = fs::read_to_string(self.path(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        serde_json::from_str(&text).unwrap()
    }

    /// A file of the test directory.
    pub fn bytes(&self, name: &str) -> Vec<u8> {
        fs::read(self.path(name)).unwrap()
    }

    /// Cap the address space of later runs at `mb` MiB (a reader that allocates what a
    /// hostile length claims then fails instead of passing).
    pub fn memory_limit_mb(&mut self, mb: u64) -> &mut Self {
        self.memory_mb = Some(mb);
        self
    }

    /// Run the binary with the arguments so far (they are then cleared); a run that takes
    /// longer than [`HANG`] is killed and fails the test.
    pub fn run(&mut self) -> Done {
        let bin = env!("CARGO_BIN_EXE_frfkit");
        let mut cmd = match self.memory_mb {
            None => std::process::Command::new(bin),
            Some(mb) => {
                let mut c = std::process::Command::new("sh");
                c.args(["-c", "ulimit -v $0 && exec \"$@\"", &(mb * 1024).to_string(), bin]);
                c
            }
        };
        let child = cmd
            .args(&self.args)
            .envs(self.env.iter().map(|(k, v)| (k, v)))
            .env_remove("RUST_BACKTRACE")
            .current_dir(self.tmp.path())
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("binary runs");
        let out = wait_bounded(child, &self.args);
        // every error line of every run, expected or not, passes the message audit
        for line in String::from_utf8_lossy(&out.stderr).lines().filter(|l| l.starts_with("frfkit: error: "))
        {
            audit_message(line);
        }
        self.args.clear();
        Done { out, dir: self.tmp.path().to_path_buf(), _tmp: Rc::clone(&self.tmp) }
    }

    /// Run and require success.
    #[track_caller]
    pub fn success(&mut self) -> Done {
        let d = self.run();
        assert!(d.out.status.success(), "expected success, got {:?}\nstderr:\n{}", d.out.status, d.stderr());
        d
    }

    /// Run and require failure with `code`, a one-line error containing every `needle`, and
    /// that none of `must_not_exist` was created.
    #[track_caller]
    pub fn fails(&mut self, code: i32, needles: &[&str], must_not_exist: &[&str]) -> Done {
        let before = listing(self.tmp.path());
        let d = self.run();
        let err = d.stderr();
        assert_eq!(d.out.status.code(), Some(code), "exit code; stderr:\n{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "one-line error expected:\n{err}");
        assert!(err.starts_with("frfkit: error: "), "{err}");
        audit_message(err.trim_end());
        for n in needles {
            assert!(err.contains(n), "stderr lacks {n:?}:\n{err}");
        }
        for f in must_not_exist {
            assert!(!self.path(f).exists(), "{f} was created by a failed run");
        }
        assert_eq!(before, listing(self.tmp.path()), "a failed run changed the directory");
        d
    }
}

/// Issue 37 item 7, checked on every expected failure: an error line stays under 200
/// characters and prints numbers in shortest round-trip or exponent form: no number with more
/// than 17 significant digits and a fraction or trailing zeros (fixed notation of 1e40), none
/// with ten or more zeros after the point (fixed notation of 1e-300). Integers up to u64 pass.
#[track_caller]
pub fn audit_message(line: &str) {
    let n = line.chars().count();
    let bad_number =
        line.split(|c: char| !(c.is_ascii_digit() || c == '.')).map(|t| t.trim_matches('.')).find(|t| {
            let significant = t.replace('.', "");
            let significant = significant.trim_start_matches('0');
            let fixed_small = t.contains(".0000000000");
            let fixed_large = significant.len() > 17
                && (t.contains('.') || significant.len() > 20 || significant.ends_with("000"));
            fixed_small || fixed_large
        });
    if let Ok(log) = std::env::var("FRFKIT_AUDIT_LOG") {
        if n >= 200 || bad_number.is_some() {
            use std::io::Write;
            let mut f = fs::OpenOptions::new().create(true).append(true).open(log).unwrap();
            writeln!(f, "{n}\t{line}").unwrap();
        }
        return;
    }
    assert!(n < 200, "error line of {n} characters:\n{line}");
    assert!(bad_number.is_none(), "{bad_number:?} in fixed notation:\n{line}");
}

/// The output of `child`, killed (and the test failed) after [`HANG`].
fn wait_bounded(child: std::process::Child, args: &[String]) -> Output {
    let id = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(HANG) {
        Ok(out) => out.expect("binary runs"),
        Err(_) => {
            let _ = std::process::Command::new("kill").args(["-9", &id.to_string()]).status();
            panic!("frfkit {} did not finish within {HANG:?}", args.join(" "));
        }
    }
}

fn listing(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let bytes = fs::read(&p).unwrap();
                out.push((p, bytes));
            }
        }
    }
    out.sort();
    out
}

impl Done {
    pub fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.out.stderr).into_owned()
    }
    pub fn json(&self, name: &str) -> serde_json::Value {
        let text = fs::read_to_string(self.dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        serde_json::from_str(&text).unwrap()
    }
    pub fn csv(&self, name: &str) -> Csv {
        Csv::read(&self.dir.join(name))
    }
    pub fn path_exists(&self, name: &str) -> bool {
        self.dir.join(name).exists()
    }
    pub fn bytes(&self, name: &str) -> Vec<u8> {
        fs::read(self.dir.join(name)).unwrap()
    }
}

/// A CSV read independently of the library: header and columns of f64.
pub struct Csv {
    pub header: Vec<String>,
    pub cols: Vec<Vec<f64>>,
}

impl Csv {
    pub fn read(path: &Path) -> Csv {
        let raw = fs::read(path).unwrap();
        let text = if path.extension().is_some_and(|e| e == "gz") {
            let mut s = String::new();
            std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(&raw[..]), &mut s).unwrap();
            s
        } else {
            String::from_utf8(raw).unwrap()
        };
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
        let mut cols = vec![Vec::new(); header.len()];
        for l in lines {
            for (i, f) in l.split(',').enumerate() {
                cols[i].push(f.parse::<f64>().unwrap());
            }
        }
        Csv { header, cols }
    }
    pub fn col(&self, name: &str) -> &[f64] {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        &self.cols[i]
    }
}

/// Numbers of a JSON array.
pub fn nums(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

/// The DFT bin `k` of `x` with the thesis' 1/√N scaling, by direct summation (test oracle,
/// independent of the library's FFT).
pub fn dft_bin(x: &[f64], k: usize) -> C64 {
    let n = x.len();
    let s: C64 = x
        .iter()
        .enumerate()
        .map(|(i, &v)| C64::from_polar(v, -std::f64::consts::TAU * ((i * k) % n) as f64 / n as f64))
        .sum();
    s / (n as f64).sqrt()
}

// ---- analytic truths shared by the simulate and estimate-frf tests ----------------------

/// ZOH discretisation of G(s) = 1/(s² + 5s + 100) at T, in closed form:
/// G(z) = A + B(z−1)/(z−e^{p1 T}) + C(z−1)/(z−e^{p2 T}) from the partial fractions of G(s)/s.
pub fn second_order_zoh(f_hz: f64, t: f64) -> C64 {
    let p1 = C64::new(-2.5, 93.75f64.sqrt());
    let p2 = p1.conj();
    let (a, b, c) = (1.0 / (p1 * p2), 1.0 / (p1 * (p1 - p2)), 1.0 / (p2 * (p2 - p1)));
    let z = C64::from_polar(1.0, std::f64::consts::TAU * f_hz * t);
    a + b * (z - 1.0) / (z - (p1 * t).exp()) + c * (z - 1.0) / (z - (p2 * t).exp())
}

/// The hydraulic model of eqs. (4.11)–(4.12) at f: C (zI − A)⁻¹ B, written out for 2×2.
pub fn hydraulic_g(f_hz: f64) -> Matrix2<C64> {
    let a = Matrix2::new(0.9952, 0.003555, -0.00202, 0.9812).map(|v| C64::new(v, 0.0));
    let b = Matrix2::new(-1.496, -0.7479, -0.6432, 0.5984).map(|v| C64::new(v, 0.0));
    let c = Matrix2::new(-0.9056, -0.223, -1.406, 0.8485).map(|v| C64::new(v, 0.0));
    let z = C64::from_polar(1.0, std::f64::consts::TAU * f_hz * 1e-3);
    let m = Matrix2::identity() * z - a;
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    let inv = Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]) / det;
    c * inv * b
}

/// The fixture PI (P s + I)/s, P = 0.001, I = 0.1, by ZOH: P + I·T/(z − 1).
pub fn pi_zoh(f_hz: f64) -> C64 {
    let z = C64::from_polar(1.0, std::f64::consts::TAU * f_hz * 1e-3);
    0.001 + 0.1 * 1e-3 / (z - 1.0)
}

pub fn inv2(m: &Matrix2<C64>) -> Matrix2<C64> {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]) / det
}

/// Compile the exported C controller `NAME.c` / `NAME.h` in `t`'s directory with a test driver
/// (needs a C compiler: `$CC` or `cc`), run a unit step on each error input for `steps`
/// samples, and check its outputs against the exported document `doc`
/// (`frfkit/discrete-controller@2`: the rational state space `e → c`, each `c_i` delayed by
/// `output_delays[i]` samples, then `T_u`, or nothing for a full controller) simulated here, to
/// 1e-9 of the largest output.
pub fn c_controller_matches_its_state_space(
    t: &mut Test,
    name: &str,
    doc: &serde_json::Value,
    steps: usize,
    what: &str,
) {
    let up = name.to_ascii_uppercase();
    let method = what; // names the case in messages
    // the C code on a unit step of each error input
    t.write(
        "main.c",
        format!(
            r#"#include <stdio.h>
#include "{name}.h"
int main(void) {{
{name}_state s;
double e[{up}_NY], u[{up}_NU];
int j, k, i;
for (j = 0; j < {up}_NY; ++j) {{
    {name}_reset(&s);
    for (k = 0; k < {steps}; ++k) {{
        for (i = 0; i < {up}_NY; ++i) e[i] = (i == j) ? 1.0 : 0.0;
        {name}_step(&s, e, u);
        for (i = 0; i < {up}_NU; ++i) printf("%.17g%c", u[i], i + 1 < {up}_NU ? ' ' : '\n');
    }}
}}
return 0;
}}
"#
        ),
    );
    let dir = t.path(".");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = std::process::Command::new(&cc)
        .current_dir(&dir)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "main.c",
            &format!("{name}.c"),
            "-o",
            "run",
        ])
        .output()
        .unwrap_or_else(|e| panic!("a C compiler ({cc}) is needed for this test: {e}"));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let run = std::process::Command::new(dir.join("run")).output().unwrap();
    let text = String::from_utf8(run.stdout).unwrap();
    let c_out: Vec<Vec<f64>> =
        text.lines().map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect()).collect();
    // the library's model of the same controller, simulated from the JSON state space
    let m = |k: &str| -> Vec<Vec<f64>> {
        doc["state_space"][k].as_array().unwrap().iter().map(crate::support::nums).collect()
    };
    let (a, b, c, dd) = (m("a"), m("b"), m("c"), m("d"));
    let (n, ny, nc) = (a.len(), dd[0].len(), dd.len());
    let delays: Vec<usize> =
        doc["output_delays"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
    assert_eq!(delays.len(), nc);
    let loops = !doc["loops"].as_array().unwrap().is_empty();
    let tu: Vec<Vec<f64>> = if loops {
        doc["tu"].as_array().unwrap().iter().map(crate::support::nums).collect()
    } else {
        (0..nc).map(|i| (0..nc).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect()
    };
    let nu = tu.len();
    for j in 0..ny {
        let mut x = vec![0.0; n];
        let mut scale: f64 = 0.0;
        let mut worst: f64 = 0.0;
        let mut history: Vec<Vec<f64>> = vec![Vec::new(); nc];
        for k in 0..steps {
            let e: Vec<f64> = (0..ny).map(|i| if i == j { 1.0 } else { 0.0 }).collect();
            for i in 0..nc {
                let ci = (0..n).map(|s| c[i][s] * x[s]).sum::<f64>()
                    + (0..ny).map(|s| dd[i][s] * e[s]).sum::<f64>();
                history[i].push(ci);
            }
            let w: Vec<f64> =
                (0..nc).map(|i| if k >= delays[i] { history[i][k - delays[i]] } else { 0.0 }).collect();
            for i in 0..nu {
                let u = (0..nc).map(|s| tu[i][s] * w[s]).sum::<f64>();
                scale = scale.max(u.abs());
                worst = worst.max((u - c_out[j * steps + k][i]).abs());
            }
            x = (0..n)
                .map(|r| {
                    (0..n).map(|s| a[r][s] * x[s]).sum::<f64>() + (0..ny).map(|s| b[r][s] * e[s]).sum::<f64>()
                })
                .collect();
        }
        assert!(worst < 1e-9 * scale, "{method}, input {j}: C vs state space {worst:e} (scale {scale:e})");
    }
}
