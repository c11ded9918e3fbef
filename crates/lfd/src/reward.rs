//! Accumulated discounted reward along paths (paper eq. 10).

use super::LfdError;

/// `Σ_t γ^t r_t` for one episode's rewards; `γ` in [0, 1].
pub fn discounted_return(rewards: &[f64], gamma: f64) -> Result<f64, LfdError> {
    if !(0.0..=1.0).contains(&gamma) {
        return Err(LfdError::BadParameter {
            name: "gamma",
            hint: "the discount factor must be within [0, 1]",
        });
    }
    if let Some(i) = rewards.iter().position(|r| !r.is_finite()) {
        return Err(LfdError::NonFinite {
            what: "reward",
            index: i,
        });
    }
    // Horner from the end: r_0 + γ (r_1 + γ (r_2 + ...)).
    Ok(rewards.iter().rev().fold(0.0, |acc, r| r + gamma * acc))
}

/// Eq. 10: `M = 1/N_x Σ_n R(x^n)`, the mean discounted return over the robot's episodes.
pub fn reward_metric(episodes: &[&[f64]], gamma: f64) -> Result<f64, LfdError> {
    if episodes.is_empty() {
        return Err(LfdError::Empty {
            what: "episode set",
        });
    }
    let mut sum = 0.0;
    for e in episodes {
        sum += discounted_return(e, gamma)?;
    }
    Ok(sum / episodes.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn returns_by_hand() {
        // 1 + 0.5·2 + 0.25·4 = 3.
        assert_eq!(discounted_return(&[1.0, 2.0, 4.0], 0.5).unwrap(), 3.0);
        // The paper's toy problem: reward 100 reached after 3 moves, γ = 0.8 -> 51.2.
        assert!((discounted_return(&[0.0, 0.0, 0.0, 100.0], 0.8).unwrap() - 51.2).abs() < 1e-12);
        assert_eq!(
            reward_metric(&[&[1.0, 2.0, 4.0], &[1.0]], 0.5).unwrap(),
            2.0
        );
        assert!(discounted_return(&[1.0], 1.5).is_err());
        assert_eq!(discounted_return(&[], 0.9).unwrap(), 0.0);
    }
}
