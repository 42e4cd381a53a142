//! Bias, RMSE and maximum error of each model on each shipped data set, in the
//! style of Shaw (2012) Tables 3 and 6-9.

use super::Table;
use crate::b0::NamedLaw;
use crate::cavity::A0Law;
use crate::data::Dataset;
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
