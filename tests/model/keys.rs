//! `ModelKey` (model/keys.rs) and the validation rules (model/validate.rs), against independent
//! oracles:
//!
//! - the key list against the leaves of the serialized `ModelConfig` (the serde tree the old
//!   `--set` edited), and every typed write against the same write through that tree; the keys
//!   of the supports model (`ModelKey::SUPPORTS`, the indexed `contacts.K.*`, `loads.K.*`)
//!   parse back to themselves;
//! - every rule at both ends of its interval: the end itself accepted or refused as the interval
//!   says, one ulp beyond refused by `ModelConfig::validate` naming the key;
//! - the printed ranges parsed back: the printed bounds are the bounds to the last bit, and the
//!   printed upper bound of `beam.omega0` is accepted by `build` (it used to be rounded up);
//! - the range `--set` names for NaN equals what validation says for the finite stand-in the old
//!   code probed with (`-f64::MAX`, `u64::MAX` for counts);
//! - errors asserted by variant and payload, and classified by `ErrorKind`.

use vibroimpact::continuation::{with_param, Param};
use vibroimpact::model::modes::beam_eigenfrequencies;
use vibroimpact::model::{
    FaceId, FaceTag, InvalidValue, KeyValue, LoadField, ModelConfig, ModelError, ModelKey,
    ModelKind, Omega0, Rule, SiteField, SupportField, ValueKind,
};
use vibroimpact::scene::{apply_set, SceneError};
use vibroimpact::stop::GapAt;
use vibroimpact::wear::{wear_evolution, WearError, WearSettings, WearStop};
use vibroimpact::{Error, ErrorKind};

/// The next representable f64 above `x` (x finite).
fn up(x: f64) -> f64 {
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

/// The next representable f64 below `x` (x finite).
fn down(x: f64) -> f64 {
    -up(-x)
}

fn leaves(v: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, c) in m {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(c, &p, out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}

fn sdof() -> ModelConfig {
    ModelConfig {
        model: ModelKind::Sdof,
        ..ModelConfig::default()
    }
}

/// The configurations every check runs on: the default beam, the uncalibrated one (force at a
/// node, omega0 the fundamental), a refined mesh with the force at a position, the s.d.o.f.
fn configs() -> Vec<ModelConfig> {
    let mut fine = ModelConfig::default();
    fine.beam.elements = 8;
    fine.contact.node = 6;
    fine.force.place_at(0.5);
    fine.beam.omega0 = Omega0::RadPerS(50.0);
    vec![
        ModelConfig::default(),
        ModelConfig::uncalibrated(),
        fine,
        sdof(),
    ]
}

#[test]
fn keys_are_the_leaves_of_the_serialized_model() {
    let mut tree = Vec::new();
    leaves(
        &serde_json::to_value(ModelConfig::default()).unwrap(),
        "",
        &mut tree,
    );
    assert_eq!(ModelKey::names(), tree);
    // The keys `--set` names in its refusal: the paper's leaves first, then those of the
    // supports model (checked below).
    assert_eq!(vibroimpact::scene::valid_keys(), ModelKey::all_names());
    for k in ModelKey::ALL {
        assert_eq!(k.name().parse::<ModelKey>().unwrap(), k);
        assert_eq!(k.to_string(), k.name());
    }
    for bad in ["beam", "no.such.key", "", "contact.gap3", "Beam.area"] {
        assert_eq!(
            bad.parse::<ModelKey>(),
            Err(ModelError::UnknownKey { key: bad.into() })
        );
    }
    // The keys of the supports model: not leaves of the paper's serialized model (empty
    // supports are left out of it), but named and parsed the same way.
    for k in ModelKey::SUPPORTS {
        assert!(!tree.contains(&k.name()), "{k}");
        assert_eq!(k.name().parse::<ModelKey>().unwrap(), k);
        assert_eq!(k.to_string(), k.name());
    }
    assert_eq!(
        ModelKey::SUPPORTS.map(|k| k.name()),
        [
            "base.amplitude",
            "base.fixed_stops",
            "sdof.w2_1",
            "sdof.w2_2"
        ]
    );
    for f in SiteField::ALL {
        for i in [0u8, 1, 3] {
            let k = ModelKey::Site(i, f);
            assert_eq!(k.name(), format!("contacts.{i}.{}", f.name()));
            assert_eq!(k.name().parse::<ModelKey>().unwrap(), k);
        }
    }
    for f in LoadField::ALL {
        for i in [1u8, 2] {
            let k = ModelKey::Load(i, f);
            assert_eq!(k.name(), format!("loads.{i}.{}", f.name()));
            assert_eq!(k.name().parse::<ModelKey>().unwrap(), k);
        }
    }
    // The message's list: the paper's keys, the supports' scalar keys, the indexed patterns.
    let all = ModelKey::all_names();
    assert_eq!(all[..24], tree[..]);
    assert_eq!(
        all.len(),
        24 + ModelKey::SUPPORTS.len()
            + ModelKey::ROD.len()
            + SiteField::ALL.len()
            + LoadField::ALL.len()
            + SupportField::ALL.len()
    );
    for k in ModelKey::ROD {
        assert!(!tree.contains(&k.name()), "{k}");
        assert_eq!(k.name().parse::<ModelKey>().unwrap(), k);
    }
    for f in SupportField::ALL {
        for i in [0u8, 2] {
            let k = ModelKey::Support(i, f);
            assert_eq!(k.name(), format!("supports.{i}.{}", f.name()));
            assert_eq!(k.name().parse::<ModelKey>().unwrap(), k);
        }
    }
    assert!(all.contains(&"contacts.K.gap_pos".to_string()));
    assert!(all.contains(&"loads.K.phase".to_string()));
}

/// A value of the key's kind different from `v`.
fn other(k: ModelKey, v: KeyValue) -> KeyValue {
    match (k.kind(), v) {
        (_, KeyValue::Number(x)) => KeyValue::Number(x * 1.5 + 0.25),
        (_, KeyValue::Count(n)) => KeyValue::Count(if n == 0 { 1 } else { n - 1 }),
        (ValueKind::OptionalCount, KeyValue::Unset) => KeyValue::Count(1),
        (ValueKind::OptionalNumber | ValueKind::Gap, KeyValue::Unset) => KeyValue::Number(0.2),
        (_, KeyValue::Switch(b)) => KeyValue::Switch(!b),
        (_, KeyValue::Model(ModelKind::Beam)) => KeyValue::Model(ModelKind::Sdof),
        (_, KeyValue::Model(ModelKind::Sdof)) => KeyValue::Model(ModelKind::Beam),
        (_, KeyValue::Omega0(Omega0::EquivalentSdof)) => KeyValue::Omega0(Omega0::FeFundamental),
        (_, KeyValue::Omega0(_)) => KeyValue::Omega0(Omega0::EquivalentSdof),
        (kind, v) => panic!("no other value for {k} ({kind:?}, {v:?})"),
    }
}

/// The JSON a [`KeyValue`] is in a scene.
fn json(v: KeyValue) -> serde_json::Value {
    match v {
        KeyValue::Number(x) => serde_json::json!(x),
        KeyValue::Count(n) => serde_json::json!(n),
        KeyValue::Switch(b) => serde_json::json!(b),
        KeyValue::Model(m) => serde_json::to_value(m).unwrap(),
        KeyValue::Omega0(o) => serde_json::to_value(o).unwrap(),
        KeyValue::End(e) => serde_json::to_value(e).unwrap(),
        KeyValue::Unset => serde_json::Value::Null,
    }
}

#[test]
fn every_key_round_trips_and_writes_what_the_serde_tree_would() {
    for cfg in configs() {
        for k in ModelKey::ALL {
            // get then set changes nothing.
            let mut c = cfg.clone();
            k.set(&mut c, k.get(&cfg)).unwrap();
            assert_eq!(c, cfg, "{k}: set(get) changed the model");
            // A new value is read back, and equals the write through the serialized tree
            // (with the old rule that a set force.node clears force.position_m and back).
            let v = other(k, k.get(&cfg));
            let mut c = cfg.clone();
            k.set(&mut c, v).unwrap();
            assert_eq!(k.get(&c), v, "{k}");
            let mut tree = serde_json::to_value(&cfg).unwrap();
            let name = k.name();
            let parts: Vec<&str> = name.split('.').collect();
            let mut node = &mut tree;
            for p in &parts[..parts.len() - 1] {
                node = node.get_mut(*p).unwrap();
            }
            let obj = node.as_object_mut().unwrap();
            if v != KeyValue::Unset {
                match k {
                    ModelKey::ForceNode => {
                        obj.insert("position_m".into(), serde_json::Value::Null);
                    }
                    ModelKey::ForcePositionM => {
                        obj.insert("node".into(), serde_json::Value::Null);
                    }
                    _ => {}
                }
            }
            obj.insert(parts[parts.len() - 1].into(), json(v));
            let via_tree: ModelConfig = serde_json::from_value(tree).unwrap();
            assert_eq!(c, via_tree, "{k} = {v:?}");
            // A gap can also be none (no stop on that side): `null` in the tree.
            if k.kind() == ValueKind::Gap {
                let mut c = cfg.clone();
                k.set(&mut c, KeyValue::Unset).unwrap();
                assert_eq!(k.get(&c), KeyValue::Unset, "{k}");
                let mut tree = serde_json::to_value(&cfg).unwrap();
                let mut node = &mut tree;
                for p in &parts[..parts.len() - 1] {
                    node = node.get_mut(*p).unwrap();
                }
                node.as_object_mut()
                    .unwrap()
                    .insert(parts[parts.len() - 1].into(), serde_json::Value::Null);
                let via_tree: ModelConfig = serde_json::from_value(tree).unwrap();
                assert_eq!(c, via_tree, "{k} = none");
            }
        }
    }
}

#[test]
fn set_refuses_a_value_of_another_kind() {
    let mut c = ModelConfig::default();
    assert_eq!(
        ModelKey::ContactGap1.set(&mut c, KeyValue::Count(2)),
        Err(ModelError::WrongType {
            key: ModelKey::ContactGap1,
            value: KeyValue::Count(2),
            expected: ValueKind::Gap,
        })
    );
    assert!(matches!(
        ModelKey::BeamElements.set(&mut c, KeyValue::Number(4.0)),
        Err(ModelError::WrongType { .. })
    ));
    assert!(matches!(
        ModelKey::Model.set(&mut c, KeyValue::Switch(true)),
        Err(ModelError::WrongType { .. })
    ));
    assert_eq!(c, ModelConfig::default());
}

/// The keys of `cfg` with a rule, and the model adjusted so that only the key under test can
/// fail (a coarse mesh needs the nodes on it).
fn ruled(cfg: &ModelConfig) -> Vec<(ModelKey, Rule)> {
    ModelKey::ALL
        .iter()
        .filter_map(|&k| k.rule(cfg).map(|r| (k, r)))
        .collect()
}

fn set_number(c: &mut ModelConfig, k: ModelKey, x: f64, integer: bool) {
    let v = if integer {
        KeyValue::Count(x as usize)
    } else {
        KeyValue::Number(x)
    };
    k.set(c, v).unwrap();
}

fn refused_for(c: &ModelConfig, k: ModelKey) -> Option<InvalidValue> {
    match c.validate() {
        Ok(()) => None,
        Err(ModelError::InvalidParameter(v)) => {
            assert_eq!(v.key, k.name(), "another key refused: {v}");
            Some(v)
        }
        Err(e) => panic!("{k}: not an invalid value: {e:?}"),
    }
}

#[test]
fn every_rule_holds_at_both_ends_of_its_interval() {
    let mut checked = 0;
    for base in configs() {
        let mut base = base;
        // Nodes and the force position at 0 so that `beam.elements = 1` and the shortest beam
        // refuse nothing else.
        base.contact.node = 0;
        if base.force.node.is_some() {
            base.force.place_at_node(0);
        }
        if base.force.position_m.is_some() {
            base.force.place_at(0.0);
        }
        for (k, rule) in ruled(&base) {
            let int = rule.is_integer();
            let iv = rule.interval();
            let step = |x: f64, dir: f64| {
                if int {
                    x + dir
                } else if dir > 0.0 {
                    up(x)
                } else {
                    down(x)
                }
            };
            for (end, closed, outward) in [(iv.lo, iv.lo_closed, -1.0), (iv.hi, iv.hi_closed, 1.0)]
            {
                if !end.is_finite() || (int && end + outward < 0.0) {
                    continue;
                }
                let mut c = base.clone();
                set_number(&mut c, k, end, int);
                assert_eq!(
                    refused_for(&c, k).is_none(),
                    closed,
                    "{k} = {end} (closed: {closed})"
                );
                let inside = if closed { end } else { step(end, -outward) };
                let mut c = base.clone();
                set_number(&mut c, k, inside, int);
                assert!(refused_for(&c, k).is_none(), "{k} = {inside} refused");
                let beyond = step(end, outward);
                let mut c = base.clone();
                set_number(&mut c, k, beyond, int);
                assert!(refused_for(&c, k).is_some(), "{k} = {beyond} accepted");
                checked += 1;
            }
            // Non-finite values are refused by every rule but the any-finite one's ends
            // (which are infinite and not checked above).
            if !int {
                for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut c = base.clone();
                    set_number(&mut c, k, x, false);
                    assert!(refused_for(&c, k).is_some(), "{k} = {x} accepted");
                }
            }
        }
    }
    // Finite ends per beam configuration: 9 spans, the 2 gaps ([-1e6, 1e6], closed), 2 damping
    // rules and the amplitude have two each (28), elements two, force.position_m two,
    // contact.node and force.node one each (the lower end 0 has no integer below), omega0 one
    // (0, open): 35; the s.d.o.f.: two gaps (4), zeta two, w2 two (1 open, the upper bound 1e6
    // times the default closed), beta two (bounded, up to 1e6 times the default): 10.
    assert_eq!(checked, 3 * 35 + 10, "interval ends checked");
}

/// The numbers inside the first `[...]` of `text`.
fn bracket(text: &str) -> (f64, f64) {
    let a = text.find('[').expect("[") + 1;
    let b = a + text[a..].find(']').expect("]");
    let (lo, hi) = text[a..b].split_once(", ").expect("lo, hi");
    (lo.parse().unwrap(), hi.parse().unwrap())
}

#[test]
fn printed_ranges_are_the_bounds_to_the_last_bit() {
    let mut checked = 0;
    for base in configs() {
        for (k, rule) in ruled(&base) {
            if !matches!(
                rule,
                Rule::Span { .. } | Rule::Below { .. } | Rule::Amplitude { .. } | Rule::Gap
            ) {
                continue;
            }
            let iv = rule.interval();
            let mut c = base.clone();
            set_number(&mut c, k, up(iv.hi), false);
            let v = refused_for(&c, k).expect("refused above the range");
            let (lo, hi) = bracket(&v.allowed);
            assert_eq!(
                (lo.to_bits(), hi.to_bits()),
                (iv.lo.to_bits(), iv.hi.to_bits()),
                "{k}: {v}"
            );
            // The printed upper bound is accepted.
            let mut c = base.clone();
            set_number(&mut c, k, hi, false);
            assert!(refused_for(&c, k).is_none(), "{k} = printed {hi} refused");
            checked += 1;
        }
    }
    // Per beam configuration 9 spans, the 2 gaps, 2 damping rules and the amplitude; the
    // s.d.o.f. its two gaps.
    assert_eq!(checked, 3 * 14 + 2);
}

#[test]
fn printed_omega0_window_is_exact_and_its_ends_are_accepted() {
    // The window is [w1 / 1e3, w1 * 1e3] around the FE fundamental (tests/model/modes.rs checks w1
    // against the continuous beam).
    let base = ModelConfig::default();
    let w1 = beam_eigenfrequencies(&base.beam).unwrap()[0];
    let mut c = base.clone();
    c.beam.omega0 = Omega0::RadPerS(1e300);
    let v = match c.build() {
        Err(ModelError::InvalidParameter(v)) => v,
        other => panic!("{other:?}"),
    };
    assert_eq!(v.key, "beam.omega0");
    let (lo, hi) = bracket(&v.allowed);
    assert_eq!((lo, hi), (w1 * 1e-3, w1 * 1e3));
    for (end, outward) in [(lo, down(lo)), (hi, up(hi))] {
        let mut c = base.clone();
        c.beam.omega0 = Omega0::RadPerS(end);
        assert!(c.build().is_ok(), "printed end {end} refused");
        c.beam.omega0 = Omega0::RadPerS(outward);
        assert!(
            matches!(c.build(), Err(ModelError::InvalidParameter(ref v)) if v.key == "beam.omega0"),
            "{outward} accepted"
        );
    }
}

#[test]
fn non_finite_values_are_told_what_validation_tells_the_old_stand_in() {
    for base in configs() {
        for k in ModelKey::ALL {
            if matches!(k.kind(), ValueKind::Switch | ValueKind::Model) {
                continue;
            }
            // The old `finite_range`: validate a stand-in outside every range and read the
            // refusal if it names this key; otherwise "a finite number".
            let integer = matches!(k.kind(), ValueKind::Count | ValueKind::OptionalCount);
            let mut probe = base.clone();
            if integer {
                k.set(&mut probe, KeyValue::Count(usize::MAX)).unwrap();
            } else {
                k.set(&mut probe, KeyValue::Number(-f64::MAX)).unwrap();
            }
            let expect = match probe.validate() {
                Err(ModelError::InvalidParameter(v)) if v.key == k.name() => v.allowed,
                _ => "a finite number".to_string(),
            };
            for raw in ["nan", "inf", "-inf", "1e999"] {
                match k.parse_value(&base, raw) {
                    Err(ModelError::InvalidParameter(v)) => {
                        assert_eq!(v.key, k.name());
                        assert_eq!(v.allowed, expect, "{k} = {raw}");
                    }
                    other => panic!("{k} = {raw}: {other:?}"),
                }
            }
        }
    }
}

#[test]
fn typed_parameters_equal_the_old_text_path() {
    // The old continuation wrote "{key}={value:e}" and re-parsed it through `--set`.
    for base in configs() {
        for k in ModelKey::ALL {
            for x in [0.3, 1.0, 1.7, 2.0, 4.0, 50.0, 1e-7, -2.5, 1e300, f64::NAN] {
                let typed = with_param(&base, 6.5, &Param::Model(k), x).map(|r| r.0);
                let mut c = base.clone();
                let text = apply_set(&mut c, &format!("{}={x:e}", k.name())).map(|()| c);
                match (typed, text) {
                    (Ok(a), Ok(b)) => assert_eq!(a, b, "{k} = {x}"),
                    (Err(ModelError::InvalidParameter(a)), Err(SceneError::InvalidValue(b))) => {
                        assert_eq!(a, b, "{k} = {x}")
                    }
                    (a, b) => panic!("{k} = {x}: typed {a:?}, text {b:?}"),
                }
            }
        }
    }
    assert_eq!(Param::parse("omega"), Ok(Param::Omega));
    assert_eq!(
        Param::parse("contact.gap1"),
        Ok(Param::Model(ModelKey::ContactGap1))
    );
    assert!(matches!(
        Param::parse("gap"),
        Err(ModelError::UnknownKey { .. })
    ));
}

#[test]
fn errors_are_classified() {
    // Bad input: a value out of range, through every layer.
    // (A negative gap is a preload now, allowed; out of range is a gap beyond 1e6 X0 either way.)
    let mut c = ModelConfig::default();
    let e = apply_set(&mut c, "contact.gap1=-2e6").unwrap_err();
    assert!(
        matches!(&e, SceneError::InvalidValue(v) if v.key == "contact.gap1" && v.value == "-2e6")
    );
    assert_eq!(e.kind(), ErrorKind::BadInput);
    let mut p = ModelConfig::default();
    apply_set(&mut p, "contact.gap1=-1").unwrap();
    assert_eq!(p.contact.gap1, Some(-1.0));
    let e = apply_set(&mut c, "no.such.key=1").unwrap_err();
    assert!(
        matches!(&e, SceneError::UnknownKey { key, valid } if key == "no.such.key" && *valid == ModelKey::all_names())
    );
    assert_eq!(Error::from(e).kind(), ErrorKind::BadInput);
    let e = apply_set(&mut c, "contact.damping=maybe").unwrap_err();
    assert!(matches!(&e, SceneError::InvalidValue(v) if v.allowed == "true or false"));
    // A valid model the integrator cannot take: undamped resonance (numerical). The tables of
    // the contact states are built on first use, so the free state's refusal comes with the
    // first step from rest.
    let mut s = sdof();
    s.sdof.zeta = 0.0;
    let sys = s.build().unwrap();
    let mut integ = vibroimpact::integrate::exact::ExactIntegrator::new(&sys, 1.0).unwrap();
    let mut st = vibroimpact::integrate::State::at_rest(&sys);
    let e = vibroimpact::integrate::Integrator::step(
        &mut integ,
        &mut st,
        vibroimpact::integrate::Time::period_start(1),
    )
    .unwrap_err();
    let e = Error::from(e);
    assert!(matches!(
        &e,
        Error::Integrate(vibroimpact::integrate::IntegrateError::Model(
            ModelError::Resonance { .. }
        ))
    ));
    assert_eq!(e.kind(), ErrorKind::Numerical);
    assert_eq!(e.kind().exit_code(), 3);
    // I/O, also behind anyhow (the binary's wrapper).
    let e = SceneError::Io {
        path: "x".into(),
        message: "cannot write".into(),
    };
    assert_eq!(e.kind(), ErrorKind::Io);
    let a = anyhow::Error::from(Error::from(e));
    assert_eq!(ErrorKind::of(a.as_ref()), ErrorKind::Io);
    assert_eq!(ErrorKind::Io.exit_code(), 2);
    let a = anyhow::Error::from(ModelError::Linalg("singular".into()));
    assert_eq!(ErrorKind::of(a.as_ref()), ErrorKind::Numerical);
}

#[test]
fn wear_reports_why_it_cannot_start_as_a_typed_cause() {
    // omega0 = 1e300 rad/s passes validation (> 0) and fails the build's window, so the
    // study's first model does not build: the cause is that bad value, not a string.
    let mut cfg = ModelConfig::default();
    cfg.beam.omega0 = Omega0::RadPerS(1e300);
    let start = vibroimpact::integrate::State::at_rest(&ModelConfig::default().build().unwrap());
    let s = WearSettings {
        omega: 6.505,
        control: vibroimpact::model::FaceId::PAPER_SITE1,
        to: 2.0,
        h: 0.01,
        k: 1,
        stop_unstable: true,
        coeff: Vec::new(),
        newton: Default::default(),
    };
    // The study assembles the model once, before it looks for the first orbit (the gaps along
    // the path are set in the assembled system), so the refusal is the model's own.
    let e = wear_evolution(&cfg, &start, &s).unwrap_err();
    assert!(
        matches!(&e, WearError::Model(ModelError::InvalidParameter(v)) if v.key == "beam.omega0"),
        "{e:?}"
    );
    assert_eq!(e.kind(), ErrorKind::BadInput);
    // No orbit at the initial gaps: the undamped s.d.o.f. at its free resonance builds, and
    // the study cannot start; the integrator's refusal is the typed cause.
    let mut res = sdof();
    res.sdof.zeta = 0.0;
    let sys = res.build().unwrap();
    let s1 = WearSettings {
        omega: 1.0,
        ..s.clone()
    };
    let e = wear_evolution(&res, &vibroimpact::integrate::State::at_rest(&sys), &s1).unwrap_err();
    match &e {
        WearError::Start { omega, cause } => {
            assert_eq!(*omega, 1.0);
            assert!(
                matches!(&**cause, WearError::OrbitLost { gaps, .. } if gaps == "x1 = 1.000000, x2 = 1.000000"),
                "{cause:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(e.kind(), ErrorKind::Numerical);
    // A stop is typed: it prints as the sentence of the text report and serializes with the tag
    // `reason`, the face as the paper's site number and the control gap as its face and value.
    let stop = WearStop::ImpactsCease {
        face: FaceTag::new(true, FaceId::PAPER_SITE2),
        at: GapAt::new(true, FaceId::PAPER_SITE1, 2.3456789),
    };
    assert_eq!(stop.to_string(), "impacts cease at site 2 at x1 = 2.345679");
    assert_eq!(
        serde_json::to_value(&stop).unwrap(),
        serde_json::json!({"reason": "impacts_cease", "face": {"site": 2}, "at": {"control": "0+", "gap": 2.3456789}})
    );
}

/// `ModelKey::read_by` agrees with the validation rules: a numeric key with a rule on one model
/// and none on the other is read by that model alone (so a sweep of it on the other is refused),
/// and every key of `sdof.*` / `beam.*` is read by its own model only.
#[test]
fn read_by_agrees_with_the_rules_of_each_model() {
    use vibroimpact::model::{ModelConfig, ModelKey, ModelKind};
    let of = |kind| ModelConfig {
        model: kind,
        ..ModelConfig::default()
    };
    let (beam, sdof) = (of(ModelKind::Beam), of(ModelKind::Sdof));
    for key in ModelKey::ALL.iter().chain(ModelKey::SUPPORTS.iter()) {
        let name = key.name();
        if name.starts_with("sdof.") {
            assert!(
                key.read_by(ModelKind::Sdof) && !key.read_by(ModelKind::Beam),
                "{name}"
            );
        }
        if name.starts_with("beam.") {
            assert!(
                key.read_by(ModelKind::Beam) && !key.read_by(ModelKind::Sdof),
                "{name}"
            );
        }
        match (key.rule(&beam).is_some(), key.rule(&sdof).is_some()) {
            (true, false) => assert!(!key.read_by(ModelKind::Sdof), "{name}"),
            (false, true) => assert!(!key.read_by(ModelKind::Beam), "{name}"),
            _ => {}
        }
        assert!(key.check_read(&beam, "param").is_ok() == key.read_by(ModelKind::Beam));
    }
}

/// The keys of the full-length rod (`beam.end0`, `beam.end1`, `gravity`, `supports.K.*`,
/// `loads.K.static`) set through their text (`--set`) give the model the scene's JSON gives.
#[test]
fn rod_keys_set_by_text_equal_the_scene_tree() {
    let sets = [
        ("beam.end0", "clamped"),
        ("beam.end1", "pinned"),
        ("gravity", "9.81"),
        ("supports.0.node", "2"),
        ("supports.0.k_tra", "1e4"),
        ("supports.0.k_rot", "50"),
        ("supports.1.node", "3"),
        ("supports.1.k_tra", "2e3"),
        ("loads.1.node", "3"),
        ("loads.1.static", "-2.5"),
    ];
    let mut c = ModelConfig::default();
    for (key, text) in sets {
        let k: ModelKey = key.parse().unwrap();
        let v = k.parse_value(&c, text).unwrap();
        k.set(&mut c, v).unwrap();
        assert_eq!(k.get(&c), v, "{key}");
    }
    let mut tree = serde_json::to_value(ModelConfig::default()).unwrap();
    let o = tree.as_object_mut().unwrap();
    o["beam"]["end0"] = "clamped".into();
    o["beam"]["end1"] = "pinned".into();
    o.insert("gravity".into(), 9.81.into());
    o.insert(
        "supports".into(),
        serde_json::json!([
            {"node": 2, "k_tra": 1e4, "k_rot": 50.0},
            {"node": 3, "k_tra": 2e3}
        ]),
    );
    o.insert(
        "loads".into(),
        serde_json::json!([{"node": 3, "amplitude": 0.0, "phase": 0.0, "static": -2.5}]),
    );
    let via_tree: ModelConfig = serde_json::from_value(tree).unwrap();
    assert_eq!(c, via_tree);
    c.validate().unwrap();
    // An unknown end names the allowed ones; a support index past the next is refused.
    let k: ModelKey = "beam.end1".parse().unwrap();
    let e = k.parse_value(&c, "welded").unwrap_err().to_string();
    assert!(
        e.contains("beam.end1") && e.contains("clamped, pinned, free, springs"),
        "{e}"
    );
    let k: ModelKey = "supports.5.node".parse().unwrap();
    let e = k.set(&mut c, KeyValue::Count(1)).unwrap_err().to_string();
    assert!(e.contains("supports.5.node") && e.contains("0..=2"), "{e}");
}
