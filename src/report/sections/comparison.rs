//! Bias, RMSE and maximum error of each model on each shipped data set, in the
//! style of Shaw (2012) Tables 3 and 6-9.

use crate::b0::LawLibrary;
use crate::b0::NamedLaw;
use crate::cavity::A0Law;
use crate::data::Dataset;
use crate::report::{Section, Table};
use crate::scene::{PreparedScene, Scene};

/// The law a model uses for a shot on the named target (None: not applicable).
pub(crate) type LawFor<'a> = Box<dyn Fn(&str) -> Option<NamedLaw> + 'a>;

/// A model: a name and the law to use for a shot on a target.
pub(crate) struct Model<'a> {
    pub name: String,
    pub law_for: LawFor<'a>,
}

/// Rows: data set x model, with n, bias, RMSE, max |error| (mm).
pub(crate) fn table(sets: &[(String, &Dataset, Vec<String>)], models: &[Model]) -> Table {
    let mut t = Table {
        header: [
            "data set",
            "model",
            "shots",
            "bias (mm)",
            "RMSE (mm)",
            "max |error| (mm)",
        ]
        .map(String::from)
        .to_vec(),
        rows: vec![],
    };
    for (name, data, ids) in sets {
        for m in models {
            let mut errs = Vec::new();
            for shot in data.shots.iter().filter(|s| ids.contains(&s.id)) {
                let (Some(obs), Some(law)) = (shot.final_depth, (m.law_for)(shot.target.name())) else {
                    continue;
                };
                let scene = PreparedScene::new(Scene::new(
                    shot.target.clone(),
                    shot.projectile.clone(),
                    vec![],
                    law,
                    A0Law::Bishop,
                ));
                if let Some(lf) = scene
                    .ok()
                    .and_then(|s| s.predict(shot.impact_velocity).ok())
                    .and_then(|p| p.result.stop.depth())
                {
                    errs.push(lf - obs.value);
                }
            }
            if errs.is_empty() {
                continue;
            }
            let n = errs.len() as f64;
            let bias = errs.iter().sum::<f64>() / n;
            let rmse = (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
            let max = errs.iter().fold(0.0f64, |a, e| a.max(e.abs()));
            t.rows.push(vec![
                name.clone(),
                m.name.clone(),
                errs.len().to_string(),
                format!("{:+.2}", bias * 1e3),
                format!("{:.2}", rmse * 1e3),
                format!("{:.2}", max * 1e3),
            ]);
        }
    }
    t
}

/// The model comparison section: model minus data per data set, for the
/// constant law, Shaw's linear and quartic laws, the bounded laws fitted in
/// this report (`bounded_laws`, by target) and the Masri-Durban model.
pub(crate) fn section(sph: &Dataset, exp: &Dataset, bounded_laws: &[(String, NamedLaw)]) -> Section {
    let by_nose = |data: &Dataset, key: &str| {
        data.shots
            .iter()
            .filter(|s| s.id.contains(key))
            .map(|s| s.id.clone())
            .collect::<Vec<_>>()
    };
    let sets = vec![
        (
            "SPH aluminium-1 (Table 3)".to_string(),
            sph,
            by_nose(sph, "aluminium-1"),
        ),
        (
            "SPH aluminium-2 (Table 3)".to_string(),
            sph,
            by_nose(sph, "aluminium-2"),
        ),
        (
            "experiments, hemisphere (Table 6)".to_string(),
            exp,
            by_nose(exp, "spherical"),
        ),
        ("experiments, cone (Table 7)".to_string(), exp, by_nose(exp, "conical")),
        ("experiments, ogive (Table 8)".to_string(), exp, by_nose(exp, "ogival")),
    ];
    let named = |name: &'static str| Model {
        name: name.to_string(),
        law_for: Box::new(move |t: &str| LawLibrary::shipped().resolve(name, Some(t)).ok()),
    };
    let bounded = bounded_laws.to_vec();
    let models = vec![
        Model {
            name: "constant b0 = 1.041".into(),
            law_for: Box::new(|_| LawLibrary::shipped().resolve("forrestal1988", None).ok()),
        },
        named("linear"),
        named("quartic"),
        Model {
            name: "bounded (fitted here)".into(),
            law_for: Box::new(move |t: &str| bounded.iter().find(|(n, _)| n == t).map(|(_, l)| l.clone())),
        },
        named("masri-durban"),
    ];
    Section {
        heading: "Constant against velocity-dependent models".into(),
        text: vec!["Model minus data for the final depth, per data set, in the style of Shaw (2012) Tables 3 and 6-9. The linear and quartic laws are Shaw's for each target; the bounded law is the one fitted above from the SPH data; the experiments are on aluminium-1 only. Cones use kB with the sin^2 correction (docs/physics.md, nose factors).".into()],
        plots: vec![],
        tables: vec![table(&sets, &models)],
    }
}
