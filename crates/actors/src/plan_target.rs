//! The balancer's [`PlanTarget`] <-> the bus's [`BalanceTarget`], field for field (the
//! same f64 values both ways). The wire's contact code is 0 (swing) or 1 (stance); any
//! other code makes the message unreadable.

use ambit_balance::{PlanFoot, PlanTarget};
use ambit_schemas::{BalanceTarget, FootState, Quat, Vec3};
use nalgebra::{Quaternion, Vector3};

fn vec3(v: &Vector3<f64>) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

fn quat(q: &Quaternion<f64>) -> Quat {
    Quat {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

fn foot_state(f: &PlanFoot) -> FootState {
    FootState {
        position: vec3(&f.position),
        orientation: quat(&f.orientation),
        contact: u32::from(f.contact),
        reserved: 0,
    }
}

fn plan_foot(f: &FootState) -> Option<PlanFoot> {
    let contact = match f.contact {
        0 => false,
        1 => true,
        _ => return None,
    };
    let (p, q) = (&f.position, &f.orientation);
    Some(PlanFoot {
        position: Vector3::new(p.x, p.y, p.z),
        orientation: Quaternion::new(q.w, q.x, q.y, q.z),
        contact,
    })
}

/// The message for `t` (header left to the publisher).
pub fn to_wire(t: &PlanTarget) -> BalanceTarget {
    BalanceTarget {
        torso_position: vec3(&t.torso_position),
        torso_orientation: quat(&t.torso_orientation),
        com: vec3(&t.com),
        left_foot: foot_state(&t.left_foot),
        right_foot: foot_state(&t.right_foot),
        ..Default::default()
    }
}

/// The plan a message carries; `None` when a foot's contact code is neither 0 nor 1.
/// Other values pass as they are (the balancer checks them).
pub fn from_wire(m: &BalanceTarget) -> Option<PlanTarget> {
    let (p, q, c) = (&m.torso_position, &m.torso_orientation, &m.com);
    Some(PlanTarget {
        torso_position: Vector3::new(p.x, p.y, p.z),
        torso_orientation: Quaternion::new(q.w, q.x, q.y, q.z),
        com: Vector3::new(c.x, c.y, c.z),
        left_foot: plan_foot(&m.left_foot)?,
        right_foot: plan_foot(&m.right_foot)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target() -> PlanTarget {
        let foot = |x: f64, contact| PlanFoot {
            position: Vector3::new(x, -0.05, 1e-17),
            orientation: Quaternion::new(0.9, 0.1, -0.3, 1.0 / 3.0),
            contact,
        };
        PlanTarget {
            torso_position: Vector3::new(0.1, 0.2 / 3.0, 0.33),
            torso_orientation: Quaternion::new(-0.5, 0.5, f64::NAN, 0.7),
            com: Vector3::new(f64::MIN_POSITIVE, -0.0, 1e300),
            left_foot: foot(0.03, true),
            right_foot: foot(-0.07, false),
        }
    }

    fn bits(t: &PlanTarget) -> Vec<u64> {
        let mut v = Vec::new();
        for x in [
            &t.torso_position,
            &t.com,
            &t.left_foot.position,
            &t.right_foot.position,
        ] {
            v.extend(x.iter().map(|a| a.to_bits()));
        }
        for q in [
            &t.torso_orientation,
            &t.left_foot.orientation,
            &t.right_foot.orientation,
        ] {
            v.extend(q.coords.iter().map(|a| a.to_bits()));
        }
        v.extend([t.left_foot.contact, t.right_foot.contact].map(u64::from));
        v
    }

    #[test]
    fn the_round_trip_is_bit_exact() {
        let t = target();
        let m = to_wire(&t);
        assert_eq!(m.torso_orientation.w.to_bits(), (-0.5f64).to_bits());
        assert_eq!(m.torso_orientation.x.to_bits(), 0.5f64.to_bits());
        assert_eq!((m.left_foot.contact, m.right_foot.contact), (1, 0));
        assert_eq!(m.left_foot.position.x, 0.03);
        assert_eq!(bits(&from_wire(&m).unwrap()), bits(&t));
    }

    #[test]
    fn a_contact_code_other_than_swing_or_stance_is_unreadable() {
        let mut m = to_wire(&target());
        m.right_foot.contact = 2;
        assert!(from_wire(&m).is_none());
    }
}
