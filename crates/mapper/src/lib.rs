//! `mapper` — topological mapping with evidential loop closing, after K. R. Beevers and
//! W. H. Huang, "Loop Closing in Topological Maps", ICRA 2005 (the specification; equation and
//! section numbers in comments refer to `loop-closing-in-topological-maps.md`, the readings of
//! ambiguous details to `algorithm-notes.md`).
//!
//! A [`Mapper`] is fed one [`CornerEvent`] per corner. It keeps the topological map (corners
//! and the measured paths between them) with a first-order pose estimate of every vertex relative
//! to the start vertex v_0, makes a loop-closing hypothesis H_k ≡ "v_k = v_0" when v_0 falls in the
//! α-confidence region of v_k, weighs every later path-length measurement as Dempster-Shafer
//! evidence for and against the hypotheses, and accepts one when its belief exceeds β.
//!
//! Outside this workspace the crate is `cornerbot_mapper`; its input types ([`CornerEvent`],
//! [`CornerKind`], from `hal`) are re-exported here, so it is the only dependency a program that
//! feeds corners of its own needs (`crates/mapper/examples/corners_from_csv.rs` reads them from
//! a CSV file).
//!
//! ```
//! use cornerbot_mapper::{
//!     CornerEvent, CornerKind, Mapper, MapperEvent, MapperParams, OdometryModel, VertexId,
//! };
//!
//! let params = MapperParams { odometry: OdometryModel::paper(10.0), ..MapperParams::default() };
//! let mut mapper = Mapper::with_start_kind(params, CornerKind::Interior).unwrap();
//! let mut events = Vec::new();
//! // Two exact laps of a 4 m × 3 m room, turning left at every (interior) corner.
//! for (i, len) in [4.0, 3.0, 4.0, 3.0, 4.0, 3.0, 4.0, 3.0].into_iter().enumerate() {
//!     let ev = CornerEvent {
//!         kind: CornerKind::Interior,
//!         path_length: len,
//!         heading_change: std::f64::consts::FRAC_PI_2,
//!         time: i as f64,
//!     };
//!     mapper.observe(&ev, &mut events);
//! }
//! let closed = mapper.accepted().expect("loop closed");
//! assert_eq!(closed.vertex, VertexId(4)); // v_4 is v_0
//! assert!(events.iter().any(|e| matches!(e, MapperEvent::HypothesisMade { .. })));
//! ```
//!
//! Modules, by concept:
//! - [`dempster`] — the Dempster-Shafer engine (masses over 2^Θ, Dempster's rule, eq. 5 expansion,
//!   conditioning, merge).
//! - [`params`] — every setting, with defaults and validation.
//! - [`odometry`] — the error model and first-order pose/covariance propagation (U_{v_i,v_0}).
//! - [`map`] — vertices, edges, the folded loop once closed.
//! - [`hypothesis`] — the region test R^α and eq. 6's initial support (Sec. III-A/B).
//! - [`disc`] — the probability content of an offset disc under a 2-D Gaussian (eq. 6's integral).
//! - [`evidence`] — L_i, z² (eq. 7), Φ (eq. 8), Φ_0 and normalisation (Sec. III-C).
//! - [`bpa`] — Algorithm 1 (COMPUTE-BPA).
//! - [`decision`] — acceptance (Sec. III-D) and nth-lap detection (Sec. V-B).
//! - [`similarity`] — self-similarity entropies (Sec. V-A).
//! - [`event`] — the event stream.
//! - [`Mapper`] — the state machine tying them together (module `mapper`, re-exported here).
#![warn(missing_docs)]

pub mod bpa;
pub mod decision;
pub mod dempster;
pub mod disc;
pub mod event;
pub mod evidence;
pub mod hypothesis;
pub mod map;
mod mapper;
pub mod odometry;
pub mod params;
pub mod similarity;

pub use dempster::{DsError, Mass, Set, MAX_FRAME};
pub use event::{BeliefCause, EvidenceTest, HypothesisBelief, MapperEvent, RejectReason, SetMass};
/// The mapper's input, re-exported from `hal` (`cornerbot_hal`).
pub use hal::{CornerEvent, CornerKind, ParseCornerKindError};
pub use hypothesis::{Fate, HypothesisId, HypothesisRecord, HypothesisState};
pub use map::{Edge, LoopClosure, LoopEdge, MapError, TopoMap, Vertex, VertexId};
pub use mapper::{Acceptance, Mapper, ObserveError, MAX_HEADING_CHANGE, MAX_PATH_LENGTH};
pub use odometry::{OdometryModel, PoseEstimate};
pub use params::{BpaReading, ChiSquareDof, EtaWeighting, MapperParams, NthLapParams, ParamError};
pub use similarity::SelfSimilarity;
