//! Above the dispatcher: what studies of the engines use. [`compare`] (both
//! engines bit for bit), [`report`] (a render's statistics as structs, the
//! `--stats` JSON), [`aov`] (per-pixel work counts as heat maps),
//! [`overlay`] (a pixel's ray tree drawn over the image), [`assemble`]
//! (a frame pasted from its crops) and [`gen`] (procedural NFF scenes).

pub mod aov;
pub mod assemble;
pub mod compare;
pub mod gen;
pub mod overlay;
pub mod report;
