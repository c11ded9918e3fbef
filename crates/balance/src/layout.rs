//! `QpLayout`: the fixed index structure of the balancer QP, computed once per model,
//! config and contact set.
//!
//! The paper's unknown `Y` (6 torso twist + controlled joint velocities, 29 for NAO) is
//! split into the *chain* (torso twist + joints that move a sole: 17) and the *free*
//! joints (head, arms: 12). With the soles fixed, `A_feet Y = b` only involves the
//! chain, so `Y = Y_p + T z` with `T = blockdiag(N, I)`: `N` a null-space basis of the
//! chain (17 - 12 = 5 columns in double support). The QP is solved in `z` (17 unknowns).

use super::config::BalanceConfig;
use super::error::BalanceError;
use super::kinematics::BASE_DOF;
use super::model::{LinkJoint, RobotModel};

/// Index maps and sparsity patterns of the reduced QP.
#[derive(Debug, Clone)]
pub struct QpLayout {
    /// Full generalised-velocity index (0..6 + dof) of each `Y` entry.
    pub y_to_full: Vec<usize>,
    /// Model dof of each controlled joint (`Y` index 6 + k).
    pub controlled: Vec<usize>,
    /// `Y` indices of the chain (base first).
    pub chain: Vec<usize>,
    /// `Y` indices of the free joints.
    pub free: Vec<usize>,
    /// Link index of each contact sole.
    pub contact_links: Vec<usize>,
    /// Link index of each frame task.
    pub task_links: Vec<usize>,
    /// Null-space dimension of the chain.
    pub null_dim: usize,
    /// Upper-triangular (row, col) pattern of the reduced Hessian, in CSC order.
    pub p_pattern: Vec<(usize, usize)>,
    /// Column pointers of that pattern.
    pub p_colptr: Vec<usize>,
}

impl QpLayout {
    /// Builds the layout; errors name the unknown joint/frame or the impossible contact set.
    pub fn new(model: &RobotModel, config: &BalanceConfig) -> Result<Self, BalanceError> {
        for j in &config.excluded_joints {
            model.dof_index(j)?;
        }
        let controlled: Vec<usize> = (0..model.dof_count())
            .filter(|&d| !config.excluded_joints.contains(&model.dofs()[d].name))
            .collect();
        let mut y_to_full: Vec<usize> = (0..BASE_DOF).collect();
        y_to_full.extend(controlled.iter().map(|d| BASE_DOF + d));
        let contact_links = config
            .contacts
            .iter()
            .map(|c| model.link_index(&c.frame))
            .collect::<Result<Vec<_>, _>>()?;
        let task_links = config
            .frame_tasks
            .iter()
            .map(|t| model.link_index(&t.frame))
            .collect::<Result<Vec<_>, _>>()?;
        // A dof moves a frame when any link it drives (mimics included) is an ancestor.
        let moves = |dof: usize, frame: usize| {
            model.links().iter().enumerate().any(|(li, l)| {
                matches!(l.joint, LinkJoint::Revolute { dof: d, .. } if d == dof)
                    && model.is_ancestor(li, frame)
            })
        };
        let mut chain: Vec<usize> = (0..BASE_DOF).collect();
        let mut free = Vec::new();
        for (k, &d) in controlled.iter().enumerate() {
            if contact_links.iter().any(|&c| moves(d, c)) {
                chain.push(BASE_DOF + k);
            } else {
                free.push(BASE_DOF + k);
            }
        }
        let m_eq = BASE_DOF * contact_links.len();
        if chain.len() <= m_eq {
            return Err(BalanceError::Config(format!(
                "contacts: {} soles need more than {m_eq} chain velocities, the model has {} \
                 (hint: fewer contacts or fewer excluded leg joints)",
                contact_links.len(),
                chain.len()
            )));
        }
        let null_dim = chain.len() - m_eq;
        let ny = y_to_full.len();
        let nz = null_dim + free.len();

        // Structural pattern of T (ny x nz).
        let mut t_pat = vec![false; ny * nz];
        for &r in &chain {
            for c in 0..null_dim {
                t_pat[r * nz + c] = true;
            }
        }
        for (k, &r) in free.iter().enumerate() {
            t_pat[r * nz + null_dim + k] = true;
        }
        // Pattern of the full Hessian: diagonal + one clique per frame task (+ the CoM task).
        let mut s_pat = vec![false; ny * ny];
        for i in 0..ny {
            s_pat[i * ny + i] = true;
        }
        for &f in &task_links {
            let support: Vec<usize> = (0..ny)
                .filter(|&i| i < BASE_DOF || moves(controlled[i - BASE_DOF], f))
                .collect();
            for &i in &support {
                for &j in &support {
                    s_pat[i * ny + j] = true;
                }
            }
        }
        // The CoM task couples every velocity (all links carry mass): a dense clique.
        if config.com_weight > 0.0 {
            s_pat.fill(true);
        }
        // P_z = T' S T (symbolic).
        let mut st = vec![false; ny * nz];
        for i in 0..ny {
            for k in 0..ny {
                if s_pat[i * ny + k] {
                    for c in 0..nz {
                        st[i * nz + c] |= t_pat[k * nz + c];
                    }
                }
            }
        }
        let mut p_pattern = Vec::new();
        let mut p_colptr = vec![0];
        for j in 0..nz {
            for i in 0..=j {
                if (0..ny).any(|r| t_pat[r * nz + i] && st[r * nz + j]) {
                    p_pattern.push((i, j));
                }
            }
            p_colptr.push(p_pattern.len());
        }
        Ok(Self {
            y_to_full,
            controlled,
            chain,
            free,
            contact_links,
            task_links,
            null_dim,
            p_pattern,
            p_colptr,
        })
    }

    /// Length of `Y` (torso twist + controlled joints).
    pub fn ny(&self) -> usize {
        self.y_to_full.len()
    }
    /// Number of reduced unknowns `z`.
    pub fn nz(&self) -> usize {
        self.null_dim + self.free.len()
    }
    /// Number of eliminated equality rows (6 per sole).
    pub fn eq_rows(&self) -> usize {
        BASE_DOF * self.contact_links.len()
    }
}
