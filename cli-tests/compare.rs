//! `frfkit compare` (identical files agree, a 1 % perturbation is found and reported, the
//! tolerances let it pass, files of different kinds are refused), `completions` and `man`.

use crate::support::Test;

#[test]
fn identical_files_agree_and_a_one_percent_change_is_reported() {
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "a.json");
    t.fixture("hydraulics/fitted-model.json", "m.json");
    let d = t.cmd("compare a.json a.json --rtol 0").success();
    let out = String::from_utf8_lossy(&d.out.stdout).into_owned();
    assert!(out.contains("agree"), "{out}");
    // 1 % on the real part of G12 at the sixth line
    let mut v = d.json("a.json");
    let x = v["re"][0][1][5].as_f64().unwrap();
    v["re"][0][1][5] = serde_json::json!(x * 1.01);
    t.write("b.json", serde_json::to_string_pretty(&v).unwrap());
    let d = t.cmd("compare a.json b.json").fails(
        1,
        &["a.json and b.json differ in 1 value(s)", "response[0][1][5]"],
        &[],
    );
    let out = String::from_utf8_lossy(&d.out.stdout).into_owned();
    assert!(out.contains("1 of") && out.contains("response[0][1][5]") && out.contains("dB"), "{out}");
    // within a 2 % relative tolerance, or 0.1 dB and 1°
    t.cmd("compare a.json b.json --rtol 0.02").success();
    t.cmd("compare a.json b.json --mag-db 0.1 --phase-deg 1").success();
    t.cmd("compare a.json b.json --mag-db 0.01 --phase-deg 0.01").fails(1, &["differ"], &[]);
    // a changed model number, a missing key
    let mut m = d.json("m.json");
    let a00 = m["state_space"]["a"][0][0].as_f64().unwrap();
    m["state_space"]["a"][0][0] = serde_json::json!(a00 * (1.0 + 1e-6));
    t.write("m2.json", serde_json::to_string(&m).unwrap());
    t.cmd("compare m.json m2.json").fails(1, &["state_space.a[0][0]"], &[]);
    t.cmd("compare m.json m2.json --rtol 1e-5").success();
    let mut m3 = d.json("m.json");
    m3.as_object_mut().unwrap().remove("fit");
    t.write("m3.json", serde_json::to_string(&m3).unwrap());
    t.cmd("compare m.json m3.json --rtol 1").fails(1, &["worst at fit"], &[]);
    // different kinds of file, bad tolerances
    t.cmd("compare a.json m.json").fails(1, &["different schemas", "frfkit/frf@1", "frfkit/model@1"], &[]);
    t.cmd("compare a.json b.json --rtol=-1").fails(2, &["--rtol"], &[]);
    t.cmd("compare a.json b.json --mag-db 0.1").fails(2, &["--phase-deg"], &[]);
}

#[test]
fn completions_and_man_pages_cover_every_subcommand() {
    let mut t = Test::new();
    let d = t.cmd("completions bash").success();
    let out = String::from_utf8_lossy(&d.out.stdout).into_owned();
    assert!(
        out.contains("_frfkit()") && out.contains("variator-fit") && out.contains("--op-mean"),
        "{}",
        &out[..200]
    );
    t.cmd("completions fish").success();
    t.cmd("completions tcsh").fails(2, &["tcsh"], &[]);
    let d = t.cmd("man --out pages").success();
    for page in ["frfkit.1", "frfkit-estimate-frf.1", "frfkit-loopshape-export.1", "frfkit-variator-fit.1"] {
        let text = String::from_utf8(d.bytes(&format!("pages/{page}"))).unwrap();
        assert!(text.contains(".TH"), "{page}");
    }
    let top = String::from_utf8(d.bytes("pages/frfkit.1")).unwrap();
    assert!(
        top.contains("compare") && top.contains("Exit codes"),
        "the top page lists the subcommands and exit codes"
    );
}
