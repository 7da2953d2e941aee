//! The classification protocol: features, kNN vote over {2S, E1, O1, O2}, then the sign rule
//! that splits 2S into vK and rvK (conventions §9).
//!
//! # The sign rule
//! The statistic is the skewness of U' over the window ([`crate::features::sign_statistic`]).
//! The wake passes below the body, and the sensor measures the tangential velocity from leading
//! to trailing edge (+x) on the lower surface. In a vK (drag) street the near row turns clockwise;
//! a clockwise vortex induces +x velocity at points above it, so each near-row vortex passing
//! under the sensor is a sharp positive peak of U', while the far (counter-clockwise) row, further
//! away, adds broad shallow negative troughs: U' is positively skewed. The rvK street is the
//! mirror image (near row counter-clockwise): sharp negative peaks, negative skewness. The mean
//! of U' does not work: over a period the two rows' contributions cancel to ~0 for both streets.
//! Skewness is also independent of the signal's amplitude and offset.
//!
//! If the statistic is exactly 0 or not finite, the label of the nearest 2S neighbour decides.
//!
//! A library header may choose another rule ([`StreetRule`]): the skewness with the sign
//! reversed (a sensor at the nose, where the surface tangent turns round), or the passing
//! frequency (a vK street drifts upstream and passes below `U_inf / L`, an rvK street above),
//! which holds at every distance and sensor position.
//!
//! # Unknown
//! A window whose nearest library entry is further than the header's `reject_distance` is no
//! wake the library knows; so is a window whose amplitude is steadier over the window
//! ([`Extraction::envelope_variation`]) than the header's `min_envelope_variation` of the class
//! it was voted (a 2P wake's pairs keep moving while they pass; a chirp voted O1 has one
//! amplitude throughout); so is a window that is periodic but no street
//! ([`periodicity::is_periodic_non_street`]: a tone without a 2nd or 3rd harmonic above the
//! noise, or a harmonic series whose harmonics are out of the phase a street locks them to;
//! field libraries only, since the other sets measure no harmonics; the phase test only for a
//! library of the mid-chord sensor). Whichever rule it is, the classification is marked
//! [`Classification::rejected`] and its answer ([`Classification::answer`]) is `None`
//! (`unknown`).

use crate::config::WINDOW_LEN;
use crate::features::{Extraction, FeatureError, FeatureSet, extract, extract_with, periodicity};
use crate::knn::{KnnError, nearest, vote};
use crate::label::{VoteClass, WakeLabel};
use crate::library::{LibraryHeader, SENSOR_X_TOLERANCE, StreetRule, Table};
use crate::shortest::Shortest;
use crate::spectrum::Spectrum;

/// The result of classifying one window.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Classification {
    /// Final label (after the sign rule for 2S).
    pub label: WakeLabel,
    /// The class that won the vote.
    pub class: VoteClass,
    /// Neighbours voting for `class`.
    pub votes: u8,
    /// Neighbours consulted (min of k and the table size).
    pub k: u8,
    /// Votes per class, indexed by `VoteClass as usize`.
    pub counts: [u8; VoteClass::COUNT],
    /// Distance to the nearest library entry (scaled features).
    pub nearest_distance: f32,
    /// Index of the nearest library entry.
    pub nearest_index: u32,
    /// Features, fit and sign statistic of the window.
    pub extraction: Extraction,
    /// The nearest entry is further than the library's rejection distance: no wake it knows.
    pub rejected: bool,
}

impl Classification {
    /// The label the classifier stands behind; `None` means `unknown`.
    pub fn answer(&self) -> Option<WakeLabel> {
        if self.rejected {
            None
        } else {
            Some(self.label)
        }
    }

    /// The answer's name: the label's, or `unknown`.
    pub fn answer_name(&self) -> &'static str {
        self.answer().map_or(UNKNOWN, WakeLabel::name)
    }
}

/// What a rejected window is answered.
pub const UNKNOWN: &str = "unknown";

/// Why a window could not be classified.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ClassifyError {
    /// Feature extraction failed.
    Features(FeatureError),
    /// The kNN query failed.
    Knn(KnnError),
    /// The features are of another set than the library.
    FeatureSetMismatch {
        /// The library's set.
        table: FeatureSet,
        /// The query's set.
        features: FeatureSet,
    },
    /// The library was built for a sensor at another position than the caller's.
    SensorPosition {
        /// The library's x/c.
        library: f32,
        /// The caller's x/c.
        sensor: f32,
    },
}

impl core::fmt::Display for ClassifyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ClassifyError::Features(_) => f.write_str("no features"),
            ClassifyError::Knn(_) => f.write_str("kNN failed"),
            ClassifyError::FeatureSetMismatch { table, features } => {
                write!(f, "library uses {table} features, the query {features}")
            }
            // Shortest, not `{}`: core's float formatting would link panic paths into firmware.
            ClassifyError::SensorPosition { library, sensor } => write!(
                f,
                "library built for a sensor at x/c = {}, this sensor is at x/c = {}",
                Shortest(*library),
                Shortest(*sensor)
            ),
        }
    }
}

impl core::error::Error for ClassifyError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            ClassifyError::Features(e) => Some(e),
            ClassifyError::Knn(e) => Some(e),
            ClassifyError::FeatureSetMismatch { .. } | ClassifyError::SensorPosition { .. } => None,
        }
    }
}

impl From<FeatureError> for ClassifyError {
    fn from(e: FeatureError) -> Self {
        ClassifyError::Features(e)
    }
}

impl From<KnnError> for ClassifyError {
    fn from(e: KnnError) -> Self {
        ClassifyError::Knn(e)
    }
}

/// vK for positive skewness, rvK for negative, `None` when it cannot tell (see module docs).
pub fn sign_rule(sign_statistic: f32) -> Option<WakeLabel> {
    if sign_statistic > 0.0 {
        Some(WakeLabel::Vk)
    } else if sign_statistic < 0.0 {
        Some(WakeLabel::Rvk)
    } else {
        None
    }
}

/// Refuses a library built for another sensor position than `sensor_x` (x/c). Callers check
/// once per library: a window from one position classified against entries simulated at
/// another is compared with signals it cannot produce.
pub fn check_sensor_position(table: &Table<'_>, sensor_x: f32) -> Result<(), ClassifyError> {
    let library = table.header().sensor_x;
    if (library - sensor_x).abs() <= SENSOR_X_TOLERANCE {
        Ok(())
    } else {
        Err(ClassifyError::SensorPosition {
            library,
            sensor: sensor_x,
        })
    }
}

/// vK or rvK for a 2S vote under `rule`; `None` when the statistic cannot tell.
pub fn street_label(rule: StreetRule, extraction: &Extraction) -> Option<WakeLabel> {
    match rule {
        StreetRule::Skewness { positive_is_vk } => {
            let s = extraction.sign_statistic;
            sign_rule(if positive_is_vk { s } else { -s })
        }
        StreetRule::Frequency { street_frequency } => {
            let mu = extraction.fundamental;
            if mu < street_frequency {
                Some(WakeLabel::Vk)
            } else if mu > street_frequency {
                Some(WakeLabel::Rvk)
            } else {
                None
            }
        }
    }
}

/// Classifies already extracted features against `table` with `k` neighbours (`k = 0`: the
/// table's default).
pub fn classify(
    table: &Table<'_>,
    extraction: &Extraction,
    k: usize,
) -> Result<Classification, ClassifyError> {
    if extraction.features.set != table.feature_set() {
        return Err(ClassifyError::FeatureSetMismatch {
            table: table.feature_set(),
            features: extraction.features.set,
        });
    }
    let k = if k == 0 { table.default_k() } else { k };
    let neighbours = nearest(table, extraction.features.as_slice(), k)?;
    // `nearest` never returns an empty list for a non-empty table.
    let (Some(v), Some(first)) = (vote(&neighbours), neighbours.first()) else {
        return Err(ClassifyError::Knn(KnnError::EmptyTable));
    };
    let label = match v.class {
        VoteClass::TwoS => {
            street_label(table.header().street_rule, extraction).unwrap_or_else(|| {
                neighbours
                    .iter()
                    .map(|n| n.label)
                    .find(|l| l.vote_class() == VoteClass::TwoS)
                    .unwrap_or(WakeLabel::Vk)
            })
        }
        VoteClass::E1 => WakeLabel::E1,
        VoteClass::O1 => WakeLabel::O1,
        VoteClass::O2 => WakeLabel::O2,
    };
    Ok(Classification {
        label,
        class: v.class,
        votes: v.count,
        k: neighbours.len() as u8,
        counts: v.counts,
        nearest_distance: first.distance,
        nearest_index: first.index,
        extraction: *extraction,
        rejected: is_rejected(table.header(), first.distance, v.class, extraction),
    })
}

/// The rejection rule of the module docs.
fn is_rejected(
    header: &LibraryHeader,
    nearest_distance: f32,
    class: VoteClass,
    extraction: &Extraction,
) -> bool {
    let steadiest = header
        .min_envelope_variation
        .get(class as usize)
        .copied()
        .unwrap_or(0.0);
    let street_phases =
        (header.sensor_x - periodicity::STREET_PHASE_SENSOR_X).abs() <= SENSOR_X_TOLERANCE;
    nearest_distance > header.reject_distance
        || extraction.envelope_variation < steadiest
        || periodicity::is_periodic_non_street(&extraction.harmonics, street_phases)
}

/// Extracts the table's feature set from `window` and classifies it: [`classify_window_with`]
/// with a 16 KiB [`crate::spectrum::Spectrum`] on the stack (about 17 KiB of stack in all). For
/// hosts; firmware calls [`classify_window_with`].
pub fn classify_window(
    table: &Table<'_>,
    window: &[f32; WINDOW_LEN],
    k: usize,
) -> Result<Classification, ClassifyError> {
    let extraction = extract(window, table.feature_set())?;
    classify(table, &extraction, k)
}

/// Extracts the table's feature set from `window` and classifies it, with the spectrum computed
/// in `scratch`: the main entry point, and the firmware path (about 1 KiB of stack;
/// [`crate::window::Window::make_contiguous`] gives `window` without a copy). Same bits as
/// [`classify_window`].
pub fn classify_window_with(
    table: &Table<'_>,
    window: &[f32; WINDOW_LEN],
    scratch: &mut Spectrum,
    k: usize,
) -> Result<Classification, ClassifyError> {
    let extraction = extract_with(window, scratch, table.feature_set())?;
    classify(table, &extraction, k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::FeatureVector;
    use crate::fit::GaussianFit;
    use crate::library::Scaling;

    fn extraction(v: [f32; 3], sign: f32) -> Extraction {
        Extraction {
            features: FeatureVector::from_slice(FeatureSet::Paper, &v).unwrap(),
            fit: GaussianFit {
                mu: v[0],
                a: v[1],
                sigma: v[2],
                rms_residual: 0.0,
                iterations: 1,
            },
            sign_statistic: sign,
            fundamental: v[0],
            envelope_variation: 0.5,
            harmonics: Default::default(),
        }
    }

    #[test]
    fn sign_rule_splits_2s_and_falls_back_to_the_nearest_2s() {
        use WakeLabel::*;
        let f = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 5.0, 0.0, 0.0];
        let l = [Rvk, Vk, E1];
        let header = LibraryHeader::new(FeatureSet::Paper, Scaling::identity(3));
        let t = Table::from_slices(&header, &f, &l).unwrap();
        let c = classify(&t, &extraction([0.1, 0.0, 0.0], 0.8), 3).unwrap();
        assert_eq!(
            (c.label, c.class, c.votes, c.k),
            (Vk, VoteClass::TwoS, 2, 3)
        );
        assert_eq!((c.nearest_index, c.nearest_distance), (0, 0.1));
        assert_eq!(
            classify(&t, &extraction([0.1, 0.0, 0.0], -0.8), 3)
                .unwrap()
                .label,
            Rvk
        );
        assert_eq!(
            classify(&t, &extraction([0.9, 0.0, 0.0], 0.0), 3)
                .unwrap()
                .label,
            Vk
        );
        assert_eq!(
            classify(&t, &extraction([0.1, 0.0, 0.0], f32::NAN), 3)
                .unwrap()
                .label,
            Rvk
        );
        assert_eq!(
            classify(&t, &extraction([4.0, 0.0, 0.0], 1.0), 1)
                .unwrap()
                .label,
            E1
        );
        // k = 0: the default (5), clamped by the table size.
        assert_eq!(
            classify(&t, &extraction([4.0, 0.0, 0.0], 1.0), 0)
                .unwrap()
                .k,
            3
        );
    }

    #[test]
    fn rejection_distance_street_rules_and_sensor_position() {
        use crate::library::StreetRule;
        use WakeLabel::*;
        let f = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 5.0, 0.0, 0.0];
        let l = [Rvk, Vk, E1];
        let mut header = LibraryHeader::new(FeatureSet::Paper, Scaling::identity(3));
        header.reject_distance = 2.0;
        let t = Table::from_slices(&header, &f, &l).unwrap();
        let near = classify(&t, &extraction([0.5, 0.0, 0.0], 0.8), 1).unwrap();
        assert!(!near.rejected);
        assert_eq!((near.answer(), near.answer_name()), (Some(Vk), "vK"));
        // (0, 2.5, 0) is 2.5 from its nearest entry (the origin): beyond 2.0.
        let far = classify(&t, &extraction([0.0, 2.5, 0.0], 0.8), 1).unwrap();
        assert!(far.rejected && far.nearest_distance > 2.0);
        assert_eq!((far.answer(), far.answer_name()), (None, UNKNOWN));
        // The envelope gate: a window voted 2S (class 0) steadier than the class's threshold is
        // unknown however near its neighbours; a threshold of another class does not apply.
        header.min_envelope_variation = [0.6, 0.0, 0.0, 0.0];
        let t = Table::from_slices(&header, &f, &l).unwrap();
        let steady = classify(&t, &extraction([0.5, 0.0, 0.0], 0.8), 1).unwrap();
        assert!(steady.rejected && steady.nearest_distance < 2.0);
        assert_eq!(steady.answer(), None);
        let mut varying = extraction([0.5, 0.0, 0.0], 0.8);
        varying.envelope_variation = 0.7;
        assert!(!classify(&t, &varying, 1).unwrap().rejected);
        header.min_envelope_variation = [0.0, 0.9, 0.9, 0.9];
        let t = Table::from_slices(&header, &f, &l).unwrap();
        assert!(
            !classify(&t, &extraction([0.5, 0.0, 0.0], 0.8), 1)
                .unwrap()
                .rejected
        );
        let e1 = classify(&t, &extraction([4.9, 0.0, 0.0], 0.8), 1).unwrap();
        assert!(e1.class == VoteClass::E1 && e1.rejected);
        header.min_envelope_variation = [0.0; VoteClass::COUNT];
        // The skewness rule reversed (a nose sensor): positive skewness is rvK.
        header.street_rule = StreetRule::Skewness {
            positive_is_vk: false,
        };
        let t = Table::from_slices(&header, &f, &l).unwrap();
        assert_eq!(
            classify(&t, &extraction([0.5, 0.0, 0.0], 0.8), 1)
                .unwrap()
                .label,
            Rvk
        );
        // The frequency rule: mu below U/L is vK whatever the skewness.
        header.street_rule = StreetRule::Frequency {
            street_frequency: 1.0,
        };
        let t = Table::from_slices(&header, &f, &l).unwrap();
        let mut slow = extraction([0.5, 0.0, 0.0], -0.8);
        slow.fundamental = 0.8;
        assert_eq!(classify(&t, &slow, 1).unwrap().label, Vk);
        slow.fundamental = 1.2;
        assert_eq!(classify(&t, &slow, 1).unwrap().label, Rvk);
        // Sensor position: the header's 0.5 accepts 0.5, refuses the nose.
        assert!(check_sensor_position(&t, 0.5).is_ok());
        assert_eq!(
            check_sensor_position(&t, 0.0),
            Err(ClassifyError::SensorPosition {
                library: 0.5,
                sensor: 0.0
            })
        );
    }

    #[test]
    fn feature_set_must_match_the_table() {
        let dim = FeatureSet::Enhanced.dim();
        let header = LibraryHeader::new(FeatureSet::Enhanced, Scaling::identity(dim));
        let f = vec![0.0; dim];
        let t = Table::from_slices(&header, &f, &[WakeLabel::E1]).unwrap();
        assert_eq!(
            classify(&t, &extraction([0.0; 3], 1.0), 1),
            Err(ClassifyError::FeatureSetMismatch {
                table: FeatureSet::Enhanced,
                features: FeatureSet::Paper
            })
        );
        let w = [0.0f32; WINDOW_LEN];
        assert!(matches!(
            classify_window(&t, &w, 1),
            Err(ClassifyError::Features(_))
        ));
    }
}
