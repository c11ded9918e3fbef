//! The episode's paths: where the robot and the human have been since the episode
//! started (their true map positions), accumulated in the view from the samples it
//! shows and cleared at each episode's START. Bounded: a point is kept only after a
//! move of [`MIN_STEP_M`], and a path over [`MAX_POINTS`] is thinned to every other
//! point (so a long episode keeps its whole shape at half the resolution).

use foxglove::messages::{Color, Point3, SceneEntity, SceneUpdate, line_primitive};

use crate::scene::{MAP_FRAME, line, timestamp};

/// Smallest move kept in a path, m.
pub const MIN_STEP_M: f64 = 0.01;
/// Most points kept per path.
pub const MAX_POINTS: usize = 4096;
/// Height of the paths above the ground, m.
pub const PATH_Z_M: f64 = 0.005;

/// Which path a point belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Who {
    /// The robot (its true ground pose).
    Robot,
    /// The human (their true position).
    Human,
}

/// One bounded path.
#[derive(Debug, Default, Clone)]
pub struct Path {
    points: Vec<Point3>,
}

impl Path {
    /// Adds `(x, y)` (m, map) if it is [`MIN_STEP_M`] from the last point kept.
    pub fn push(&mut self, x: f64, y: f64) {
        if !(x.is_finite() && y.is_finite()) {
            return;
        }
        if let Some(last) = self.points.last()
            && (last.x - x).hypot(last.y - y) < MIN_STEP_M
        {
            return;
        }
        if self.points.len() >= MAX_POINTS {
            let mut i = 0;
            self.points.retain(|_| {
                i += 1;
                i % 2 == 1
            });
        }
        self.points.push(Point3 { x, y, z: PATH_Z_M });
    }

    /// The points kept, oldest first.
    pub fn points(&self) -> &[Point3] {
        &self.points
    }
}

/// The robot's and the human's paths of the current episode.
#[derive(Debug, Default, Clone)]
pub struct Paths {
    /// The robot's path.
    pub robot: Path,
    /// The human's path.
    pub human: Path,
    /// Whether a point was added or the paths cleared since the last [`Paths::scene`].
    pub changed: bool,
    /// Episodes started (START seen).
    pub episodes: u64,
}

const ROBOT_COLOR: Color = Color {
    r: 0.2,
    g: 0.4,
    b: 1.0,
    a: 1.0,
};
const HUMAN_COLOR: Color = Color {
    r: 0.1,
    g: 0.8,
    b: 0.2,
    a: 1.0,
};

impl Paths {
    /// Adds a position of `who`.
    pub fn push(&mut self, who: Who, x: f64, y: f64) {
        let p = match who {
            Who::Robot => &mut self.robot,
            Who::Human => &mut self.human,
        };
        let n = p.points.len();
        p.push(x, y);
        self.changed |= p.points.len() != n || n >= MAX_POINTS;
    }

    /// A new episode: both paths start again.
    pub fn restart(&mut self) {
        self.robot.points.clear();
        self.human.points.clear();
        self.episodes += 1;
        self.changed = true;
    }

    /// The paths as line strips in the map (`paths/robot`, `paths/human`).
    pub fn scene(&mut self, stamp_ns: u64) -> SceneUpdate {
        self.changed = false;
        let entity = |id: &str, path: &Path, color: Color| SceneEntity {
            timestamp: Some(timestamp(stamp_ns)),
            frame_id: MAP_FRAME.to_string(),
            id: id.into(),
            lines: vec![line(
                line_primitive::Type::LineStrip,
                0.015,
                color,
                path.points.clone(),
            )],
            metadata: vec![foxglove::messages::KeyValuePair {
                key: "episode".into(),
                value: self.episodes.to_string(),
            }],
            ..Default::default()
        };
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![
                entity("paths/robot", &self.robot, ROBOT_COLOR),
                entity("paths/human", &self.human, HUMAN_COLOR),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_keeps_moves_of_a_centimetre_and_stays_bounded() {
        let mut p = Paths::default();
        p.push(Who::Robot, 0.0, 0.0);
        p.push(Who::Robot, 0.005, 0.0); // under 1 cm: not kept
        p.push(Who::Robot, 0.02, 0.0);
        assert_eq!(p.robot.points().len(), 2);
        for i in 0..3 * MAX_POINTS {
            p.push(Who::Human, i as f64 * 0.02, 0.0);
        }
        let n = p.human.points().len();
        assert!(n <= MAX_POINTS && n > MAX_POINTS / 4, "{n}");
        // Thinned, not cut: the first and the newest points are still there.
        assert_eq!(p.human.points()[0].x, 0.0);
        let last = p.human.points().last().unwrap().x;
        assert!((last - (3 * MAX_POINTS - 1) as f64 * 0.02).abs() < 1e-9);
        let s = p.scene(5);
        assert_eq!(s.entities.len(), 2);
        assert_eq!(s.entities[1].lines[0].points.len(), n);
        p.restart();
        assert!(p.robot.points().is_empty() && p.human.points().is_empty());
        assert!(p.changed);
    }
}
