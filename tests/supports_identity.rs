//! N = 1 reproduces the one-site model bit for bit (issue 14): the multi-site integrator
//! ([`MultiExact`]) on [`Supported::from_system`] gives exactly the events and states of the
//! one-site [`ExactIntegrator`] (every `f64` compared by its bits, not to a tolerance: the same
//! operations in the same order), on the default beam, the default s.d.o.f., the beam with the
//! contact dashpot and a beam with unequal gaps.

use vibroimpact::integrate::exact::ExactIntegrator;
use vibroimpact::integrate::multi::{MultiExact, MultiState, MultiStep};
use vibroimpact::integrate::{Integrator, State, Step, Time};
use vibroimpact::model::supports::Supported;
use vibroimpact::model::{ModelConfig, ModelKind, System};

fn compare(label: &str, sys: &System, omega: f64, periods: u64) -> usize {
    let mut one = ExactIntegrator::new(sys, omega).expect("one-site integrator");
    let sup = Supported::from_system(sys);
    let mut multi = MultiExact::new(&sup, omega).expect("multi-site integrator");
    let mut a = State::at_rest(sys);
    let mut b = MultiState::at_rest(&sup);
    let until = Time::period_start(periods);
    let mut events = 0;
    loop {
        let sa = one.step(&mut a, until).expect("one-site step");
        let sb = multi.step(&mut b, until).expect("multi step");
        let bits = |y: &nalgebra::DVector<f64>| y.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&a.y),
            bits(&b.y),
            "{label}: states differ after {events} events"
        );
        assert_eq!(
            a.time, b.time,
            "{label}: times differ after {events} events"
        );
        assert_eq!(
            Some(a.contact),
            b.faces.one_site(),
            "{label}: contact states differ"
        );
        match (sa, sb) {
            (Step::Reached, MultiStep::Reached) => return events,
            (Step::Contact(e), MultiStep::Contact) => {
                let ev = multi.events();
                assert_eq!(
                    ev.len(),
                    1,
                    "{label}: a one-site switch is never simultaneous"
                );
                let f = ev[0];
                assert_eq!(
                    (
                        e.tau.to_bits(),
                        e.x.to_bits(),
                        e.v.to_bits(),
                        e.site,
                        e.kind
                    ),
                    (
                        f.tau.to_bits(),
                        f.x.to_bits(),
                        f.v.to_bits(),
                        f.side.paper_site(),
                        f.kind
                    ),
                    "{label}: event {events} differs: {e:?} vs {f:?}"
                );
                events += 1;
            }
            other => panic!("{label}: step outcomes differ after {events} events: {other:?}"),
        }
    }
}

#[test]
fn one_site_is_bit_identical_to_the_paper_model() {
    let beam = ModelConfig::default().build().unwrap();
    let n = compare("default beam, omega 6.505", &beam, 6.505, 40);
    assert!(n > 40, "the comparison needs impacts, got {n}");
    compare("default beam, omega 3.2", &beam, 3.2, 30);
    let mut c = ModelConfig::default();
    c.contact.damping = true;
    compare("beam with contact dashpot", &c.build().unwrap(), 6.505, 30);
    let mut c = ModelConfig::default();
    c.contact.gap1 = 0.7;
    c.contact.gap2 = 1.6;
    compare("beam with unequal gaps", &c.build().unwrap(), 5.0, 30);
    let mut c = ModelConfig::default();
    c.model = ModelKind::Sdof;
    let sdof = c.build().unwrap();
    let n = compare("s.d.o.f., omega 4.4", &sdof, 4.4, 200);
    assert!(n > 100, "the comparison needs impacts, got {n}");
}
