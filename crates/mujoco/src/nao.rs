//! NAO H25 V5.0 facts the URDF does not carry and the MJCF needs: collision primitives,
//! FSR and IMU positions, servo gains, the floor. Positions in the URDF link frames, m.
//!
//! FSR and IMU positions are those of the public nao_description URDF (BSD), whose
//! `*_sensor_fixedjoint`s the project's URDF leaves out; the sole box is the walk's
//! ([`ambit_walk::support::SOLE_X`], [`ambit_walk::support::SOLE_Y_LEFT`]); the other
//! primitives are this project's estimates of NAO's outline (574 mm tall).

use ambit_walk::support::{SOLE_X, SOLE_Y_LEFT};

/// Height of the ankle above the sole (URDF `l_ankle` -> `l_sole`), m.
pub const ANKLE_HEIGHT: f64 = 0.04511;

/// Thickness of the foot box above the sole, m.
pub const FOOT_THICKNESS: f64 = 0.015;

/// The four FSR names of a foot, in NAOqi's order.
pub const FSR_NAMES: [&str; 4] = ["FrontLeft", "FrontRight", "RearLeft", "RearRight"];

/// FSR positions of the left foot in its sole frame (x, y), m, in [`FSR_NAMES`] order.
pub const FSR_LEFT: [[f64; 2]; 4] = [
    [0.07025, 0.0299],
    [0.07025, -0.0231],
    [-0.03025, 0.0299],
    [-0.02965, -0.0191],
];

/// FSR positions of the right foot in its sole frame (x, y), m, in [`FSR_NAMES`] order.
pub const FSR_RIGHT: [[f64; 2]; 4] = [
    [0.07025, 0.0231],
    [0.07025, -0.0299],
    [-0.03025, 0.0191],
    [-0.02965, -0.0299],
];

/// Torso accelerometer position in the torso frame, m.
pub const ACCELEROMETER: [f64; 3] = [-0.008, 0.00606, 0.027];
/// Torso gyrometer position in the torso frame, m.
pub const GYROMETER: [f64; 3] = [-0.008, 0.006, 0.029];

/// Floor friction: sliding, torsional, rolling (rubber soles on a carpet).
pub const FLOOR_FRICTION: [f64; 3] = [1.0, 0.005, 0.0001];

/// Physics time step, s (10 steps per 20 ms control period).
pub const TIMESTEP: f64 = 0.002;

/// Position-servo gain of a joint at stiffness 1, N m/rad: the joint's URDF torque limit
/// reached at this position error (NAO's servos saturate within a few degrees), rad.
pub const SERVO_SATURATION_ERROR: f64 = 0.05;
/// Servo damping as a fraction of the gain, s (`kv = SERVO_DAMPING_TIME * kp`).
pub const SERVO_DAMPING_TIME: f64 = 0.02;

/// Reflected motor inertia (armature) of a joint, kg m^2: NAO's leg motors sit behind
/// gear ratios of about 130-200:1, its arm and head motors behind smaller ones.
pub fn armature(joint: &str) -> f64 {
    if is_leg(joint) { 0.005 } else { 0.002 }
}

/// Whether `joint` is a leg joint (`[LR]Hip*`, `[LR]Knee*`, `[LR]Ankle*`).
pub fn is_leg(joint: &str) -> bool {
    let j = joint.trim_start_matches(['L', 'R']);
    j.starts_with("Hip") || j.starts_with("Knee") || j.starts_with("Ankle")
}

/// One collision primitive attached to a link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    /// A capsule between two points, radius, m.
    Capsule {
        /// First end.
        from: [f64; 3],
        /// Second end.
        to: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// A box: centre and half-sizes, m.
    Box {
        /// Centre.
        centre: [f64; 3],
        /// Half-sizes.
        half: [f64; 3],
    },
    /// A sphere: centre and radius, m.
    Sphere {
        /// Centre.
        centre: [f64; 3],
        /// Radius.
        radius: f64,
    },
}

/// The sole box of a foot link (`l_ankle` / `r_ankle` frame): the walk's sole outline,
/// [`FOOT_THICKNESS`] thick, its bottom face on the sole.
pub fn foot_box(left: bool) -> Primitive {
    let (y0, y1) = if left {
        (SOLE_Y_LEFT[0], SOLE_Y_LEFT[1])
    } else {
        (-SOLE_Y_LEFT[1], -SOLE_Y_LEFT[0])
    };
    Primitive::Box {
        centre: [
            0.5 * (SOLE_X[0] + SOLE_X[1]),
            0.5 * (y0 + y1),
            -ANKLE_HEIGHT + 0.5 * FOOT_THICKNESS,
        ],
        half: [
            0.5 * (SOLE_X[1] - SOLE_X[0]),
            0.5 * (y1 - y0),
            0.5 * FOOT_THICKNESS,
        ],
    }
}

/// The collision primitives of a URDF link (empty for links NAO's outline does not need).
pub fn primitives(link: &str) -> Vec<Primitive> {
    let side = |y: f64| {
        if link.starts_with('R') || link.starts_with("r_") {
            -y
        } else {
            y
        }
    };
    match link {
        "torso" => vec![Primitive::Box {
            centre: [-0.01, 0.0, 0.03],
            half: [0.05, 0.06, 0.08],
        }],
        "Head" => vec![Primitive::Sphere {
            centre: [0.0, 0.0, 0.055],
            radius: 0.065,
        }],
        "LThigh" | "RThigh" => vec![Primitive::Capsule {
            from: [0.0, 0.0, -0.015],
            to: [0.0, 0.0, -0.085],
            radius: 0.03,
        }],
        "LTibia" | "RTibia" => vec![Primitive::Capsule {
            from: [0.0, 0.0, -0.015],
            to: [0.0, 0.0, -0.085],
            radius: 0.028,
        }],
        "l_ankle" => vec![foot_box(true)],
        "r_ankle" => vec![foot_box(false)],
        "LBicep" | "RBicep" => vec![Primitive::Capsule {
            from: [0.015, 0.0, 0.0],
            to: [0.09, side(0.01), 0.0],
            radius: 0.025,
        }],
        "LForeArm" | "RForeArm" => vec![Primitive::Capsule {
            from: [0.0, 0.0, 0.0],
            to: [0.05, 0.0, 0.0],
            radius: 0.022,
        }],
        "l_wrist" | "r_wrist" => vec![Primitive::Capsule {
            from: [0.01, 0.0, 0.0],
            to: [0.06, 0.0, -0.01],
            radius: 0.018,
        }],
        _ => Vec::new(),
    }
}

/// The four FSR regions of a foot in its ankle frame: boxes (centre, half-sizes) that
/// split the sole into quadrants at the midpoints between the FSRs, in [`FSR_NAMES`]
/// order. A MuJoCo touch sensor sums the normal forces of the contacts inside its site,
/// so each FSR reads the load on its quadrant of the sole.
pub fn fsr_regions(left: bool) -> [([f64; 3], [f64; 3]); 4] {
    let fsr = if left { FSR_LEFT } else { FSR_RIGHT };
    let (y0, y1) = if left {
        (SOLE_Y_LEFT[0], SOLE_Y_LEFT[1])
    } else {
        (-SOLE_Y_LEFT[1], -SOLE_Y_LEFT[0])
    };
    let x_split = 0.5 * (fsr[0][0] + fsr[2][0]);
    let y_split = 0.5 * (fsr[0][1] + fsr[1][1]);
    // Front/rear x-extent and left/right y-extent of each FSR's quadrant.
    let xs = [
        (x_split, SOLE_X[1]),
        (x_split, SOLE_X[1]),
        (SOLE_X[0], x_split),
        (SOLE_X[0], x_split),
    ];
    let ys = [(y_split, y1), (y0, y_split), (y_split, y1), (y0, y_split)];
    // Contacts of a box on a plane sit at its corners, on the sole's outline: the outer
    // edges reach past it so that no corner lies on a region's boundary.
    let m = 0.005;
    let (xs, ys) = (
        xs.map(|(a, b)| {
            (
                if a == SOLE_X[0] { a - m } else { a },
                if b == SOLE_X[1] { b + m } else { b },
            )
        }),
        ys.map(|(a, b)| {
            (
                if a == y0 { a - m } else { a },
                if b == y1 { b + m } else { b },
            )
        }),
    );
    let z_half = 0.01;
    std::array::from_fn(|i| {
        let (xa, xb) = xs[i];
        let (ya, yb) = ys[i];
        (
            [0.5 * (xa + xb), 0.5 * (ya + yb), -ANKLE_HEIGHT],
            [0.5 * (xb - xa), 0.5 * (yb - ya), z_half],
        )
    })
}
