//! Wheel–rail contact: rigid contact geometry of a wheelset on its track, the Hertz
//! ellipse, Kalker's linear creep coefficients and the saturated creep forces.
//!
//! The tables of [`table`] are what the dynamics reads in its hot path; they are built
//! once per wear step from the current profiles by [`geometry`].

pub mod conicity;
pub mod creep;
pub mod geometry;
pub mod hertz;
pub mod kalker;
pub(crate) mod slopes;
pub mod table;
