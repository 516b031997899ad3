//! The paper's own figures, quoted for reference from `shared/reference/soundspaces-spec.md`
//! (§5 PPO budget, §7 Tables I and II): the only numbers in the results doc that are typed by hand.

use crate::{Family, Hearing, Method};

/// The reference's AV-Nav training budget per family, in env steps: 30 M on Replica, 60 M on
/// MP3D (`soundspaces-spec.md`, PPO table).
pub fn reference_env_steps(family: Family) -> f64 {
    if family == Family::House {
        60e6
    } else {
        30e6
    }
}
/// SR / SPL / SNA the paper reports (Table I, II), from `soundspaces-spec.md` §7. `None` where
/// the spec does not quote it.
pub fn paper(method: Method, dataset: &str, hearing: Hearing) -> Option<[f64; 3]> {
    match (method, dataset, hearing) {
        (Method::AvNav, "Replica", Hearing::Unheard) => Some([0.576, 0.394, 0.180]),
        (Method::AvNav, "MP3D", Hearing::Unheard) => Some([0.359, 0.105, 0.109]),
        (Method::Sa2AvNav, "Replica", Hearing::Unheard) => Some([0.823, 0.606, 0.330]),
        (Method::Sa2AvNav, "MP3D", Hearing::Unheard) => Some([0.602, 0.198, 0.171]),
        (Method::Sa2AvNav, "Replica", Hearing::Heard) => Some([0.898, 0.689, 0.400]),
        (Method::AvNavLocationOnly, "Replica", Hearing::Unheard) => Some([0.749, 0.584, 0.292]),
        (Method::AvNavClassifierOnly, "Replica", Hearing::Unheard) => Some([0.766, 0.588, 0.266]),
        _ => None,
    }
}

/// The Direction Follower's SR / SPL / SNA in the paper's Table I, from `soundspaces-spec.md` §7:
/// heard only (its unheard Replica row has SR < SPL, probably swapped columns, so it is not
/// quoted).
pub fn paper_direction_follower(dataset: &str, hearing: Hearing) -> Option<[f64; 3]> {
    match (dataset, hearing) {
        ("Replica", Hearing::Heard) => Some([0.720, 0.547, 0.411]),
        ("MP3D", Hearing::Heard) => Some([0.412, 0.232, 0.238]),
        _ => None,
    }
}
