//! `[simulation]` settings that reach `sprung::StepSettings`: `energy = "on" | "off"` turns
//! the energy account on or off; the other settings keep `StepSettings`' defaults.

use crate::common::{SIM, base, err, has, line_of, parse};
use sprung::StepSettings;

fn with_sim(extra: &str) -> String {
    base().replacen(SIM, &format!("{SIM}{extra}\n"), 1)
}

#[test]
fn energy_defaults_to_on_and_off_turns_the_account_off() {
    let on = parse(&base()).unwrap();
    assert!(on.simulation.energy_tracking);
    let w = on.build::<f64>().unwrap();
    assert_eq!(
        w.settings(),
        StepSettings {
            dt: 0.001,
            ..StepSettings::default()
        },
        "a scene's world steps with the defaults but for what its table says"
    );
    let off = parse(&with_sim("energy = \"off\"")).unwrap();
    assert!(!off.simulation.energy_tracking);
    let mut w = off.build::<f64>().unwrap();
    assert!(!w.settings().energy_tracking);
    w.step_n(20).unwrap();
    assert_eq!(w.steps(), 20);
    // Off, nothing is booked: a dragged run dissipates nothing in the books.
    let dragged = |energy: &str| {
        let text = with_sim(&format!(
            "energy = \"{energy}\"\ndamping = {{ drag = 0.5 }}"
        ));
        let mut w = parse(&text).unwrap().build::<f64>().unwrap();
        w.step_n(20).unwrap();
        w.energy().dissipated
    };
    assert!(dragged("on") > 0.0);
    assert_eq!(dragged("off"), 0.0);
}

#[test]
fn a_bad_energy_value_names_the_key_and_the_values_allowed() {
    let text = with_sim("energy = \"maybe\"");
    let msg = err(&text);
    has(
        &msg,
        &[
            &format!("bad.toml:{}", line_of(&text, "energy = ")),
            "energy",
            "unknown energy setting 'maybe'; expected one of: on, off",
        ],
    );
    let msg = err(&with_sim("energy = true"));
    has(&msg, &["energy", "string"]);
}
