//! Distributed rendering: a mesh too large for one process, in pieces over the ranks of an MPI job
//! (`mpiexec -n N tetvr render FILE.pvtu`), rendered exactly for any partition by deep sort-last
//! compositing.
//!
//! Each rank reads only its pieces (`piece`), finds with the others where the pieces meet
//! (`interfaces`, through `rendezvous`), resolves what must agree over all ranks (`scene`), ray casts
//! its piece into runs per pixel and composites its share of the tiles (`render`). All of it is
//! written against `Comm`: MPI carries it under `mpiexec` (`mpi`, feature `mpi`), threads in the tests
//! (`LocalComm`).

pub mod comm;
pub mod interfaces;
pub mod isosurface;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod piece;
pub mod render;
pub mod rendezvous;
pub mod scene;

pub use comm::{Comm, CommExt, LocalComm, Single};
pub use piece::LocalPiece;
pub use render::{render, RankStats};
pub use scene::{scene, DistributedScene};
