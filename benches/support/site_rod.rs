//! The many-site rod of the scaling benches: the paper's beam on `elements` elements with `s`
//! two-sided sites (gaps 1) at nodes `e k / s`, `k = 1..s` (the last one the paper's site
//! `contact.node`, the others `contacts.K.node`), then the `extra` `--set` values.

use vibroimpact::model::{ModelConfig, System};
use vibroimpact::scene::apply_sets;

/// The rod of `elements` elements and `sites` sites with the `extra` settings applied.
pub fn site_rod(elements: usize, sites: usize, extra: &[String]) -> System {
    let mut sets = vec![format!("beam.elements={elements}")];
    for k in 1..=sites {
        let node = elements * k / sites;
        if k == sites {
            sets.push(format!("contact.node={node}"));
        } else {
            sets.push(format!("contacts.{k}.node={node}"));
        }
    }
    sets.extend(extra.iter().cloned());
    let mut cfg = ModelConfig::default();
    apply_sets(&mut cfg, &sets).unwrap();
    cfg.build().unwrap()
}
