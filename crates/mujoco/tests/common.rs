//! Shared by the MJCF tests: the reference joint table (a copy of the public
//! nao_description's NAO V5.0 joint limits, tests/fixtures/nao_v50_joints.tsv).

/// One row of the reference table.
#[allow(dead_code)]
pub struct RefJoint {
    pub name: String,
    pub lower: f64,
    pub upper: f64,
    pub effort: f64,
    pub velocity: f64,
    pub mimic: Option<String>,
}

/// The 26 rows.
pub fn reference_joints() -> Vec<RefJoint> {
    include_str!("fixtures/nao_v50_joints.tsv")
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            let num = |i: usize| {
                f[i].parse::<f64>()
                    .unwrap_or_else(|e| panic!("{l}: column {i}: {e}"))
            };
            RefJoint {
                name: f[0].to_string(),
                lower: num(5),
                upper: num(6),
                effort: num(7),
                velocity: num(8),
                mimic: f
                    .get(9)
                    .map(|s| s.trim())
                    .filter(|s| !s.is_empty())
                    .map(str::to_string),
            }
        })
        .collect()
}
