//! `Comm` over MPI (rsmpi over the system's MPI library: Debian's OpenMPI in CI). Messages of any
//! size: MPI counts are 32-bit, so the all-to-all sends 8-byte words (up to 16 GiB a rank) after one
//! exchange of the true lengths.

use super::comm::Comm;
use crate::Result;
use mpi::datatype::{Partition, PartitionMut};
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;

/// The environment variables a launcher sets to the number of ranks: OpenMPI's `mpiexec`, MPICH's
/// and Slurm's `srun` (PMI).
const LAUNCHER_SIZE: [&str; 2] = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"];

/// The ranks of this MPI job.
pub struct MpiComm {
    world: SimpleCommunicator,
    rank: u32,
    size: u32,
    // Dropped last: finalizes MPI.
    _universe: Universe,
}

/// Whether a launcher started this process as one of several ranks (read before MPI starts, so a
/// plain run never initializes MPI).
pub fn launched() -> bool {
    LAUNCHER_SIZE.iter().any(|v| std::env::var(v).ok().and_then(|s| s.parse::<u32>().ok()).is_some_and(|n| n > 1))
}

/// The job's communicator where this process is one of several ranks; None for a plain run (or a
/// job of one rank), which then behaves exactly as without MPI. A panic on any rank prints one line
/// naming the rank and aborts the job, so no rank waits for it.
pub fn world() -> Option<MpiComm> {
    if !launched() {
        return None;
    }
    let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Funneled)?;
    let world = universe.world();
    let (rank, size) = (world.rank() as u32, world.size() as u32);
    if size < 2 {
        return None;
    }
    share_cores();
    std::panic::set_hook(Box::new(move |info| {
        eprintln!("tetvr: error: rank {rank}: internal error: {info}");
        // SAFETY: MPI is initialized (this hook is set after it) and MPI_Abort only ends the job.
        unsafe {
            mpi::ffi::MPI_Abort(mpi::ffi::RSMPI_COMM_WORLD, 2);
        }
    }));
    Some(MpiComm { world, rank, size, _universe: universe })
}

/// The variables launchers set to the ranks on this node.
const LAUNCHER_LOCAL_SIZE: [&str; 2] = ["OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"];

/// Give each rank on a node its share of the node's cores for its threads (unless RAYON_NUM_THREADS
/// says otherwise): N ranks with a thread per core each would run N threads on every core.
fn share_cores() {
    if std::env::var_os("RAYON_NUM_THREADS").is_some() {
        return;
    }
    let local = LAUNCHER_LOCAL_SIZE.iter().find_map(|v| std::env::var(v).ok()?.parse::<usize>().ok()).unwrap_or(1).max(1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // Fails only where the pool was already built, which keeps it.
    rayon::ThreadPoolBuilder::new().num_threads((cores / local).max(1)).build_global().ok();
}

impl MpiComm {
    /// End every rank of the job now with `code` (for a failure the other ranks did not see).
    pub fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }
}

impl MpiComm {
    /// `n` as an MPI count, or the job ends: the other ranks are already inside the exchange, so
    /// an error returned here would leave them waiting.
    fn count(&self, n: usize, what: &str) -> Count {
        Count::try_from(n).unwrap_or_else(|_| {
            eprintln!("tetvr: error: rank {}: {what}: {n} elements is past MPI's 32-bit counts; use more ranks or a smaller image", self.rank);
            self.abort(2)
        })
    }
}

/// `n` zeroed elements in a heap allocation even when `n` is 0: an empty Vec's dangling pointer
/// of a 1-byte type is address 1, which is MPI_IN_PLACE to OpenMPI.
fn buffer<T: Clone + Default>(n: usize) -> Vec<T> {
    let mut v = vec![T::default(); n.max(1)];
    v.truncate(n);
    v
}

/// `bytes` in a heap allocation (see `buffer`).
fn owned(bytes: &[u8]) -> Vec<u8> {
    let mut v = Vec::with_capacity(bytes.len().max(1));
    v.extend_from_slice(bytes);
    v
}

/// Offsets of consecutive blocks of these sizes.
fn displacements(counts: &[Count]) -> Vec<Count> {
    counts.iter().scan(0, |at, &c| Some(std::mem::replace(at, *at + c))).collect()
}

impl Comm for MpiComm {
    fn rank(&self) -> u32 {
        self.rank
    }

    fn size(&self) -> u32 {
        self.size
    }

    fn all_to_all(&self, to: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>> {
        super::comm::one_message_per_rank(self, &to)?;
        let n = self.size as usize;
        let lengths: Vec<u64> = to.iter().map(|m| m.len() as u64).collect();
        let mut incoming = vec![0u64; n];
        self.world.all_to_all_into(&lengths[..], &mut incoming[..]);
        let words = |len: u64| len.div_ceil(8) as usize;
        let send_counts: Vec<Count> = lengths.iter().map(|&l| self.count(words(l), "8-byte words of runs sent")).collect();
        let recv_counts: Vec<Count> = incoming.iter().map(|&l| self.count(words(l), "8-byte words of runs received")).collect();
        self.count(send_counts.iter().map(|&c| c as usize).sum(), "8-byte words of runs sent");
        self.count(recv_counts.iter().map(|&c| c as usize).sum(), "8-byte words of runs received");
        let mut send: Vec<u64> = Vec::with_capacity(send_counts.iter().map(|&c| c as usize).sum::<usize>().max(1));
        for m in &to {
            let start = send.len();
            send.resize(start + words(m.len() as u64), 0);
            bytemuck::cast_slice_mut::<u64, u8>(&mut send[start..])[..m.len()].copy_from_slice(m);
        }
        drop(to);
        let mut recv: Vec<u64> = buffer(recv_counts.iter().map(|&c| c as usize).sum());
        let (send_displs, recv_displs) = (displacements(&send_counts), displacements(&recv_counts));
        {
            let outgoing = Partition::new(&send[..], &send_counts[..], &send_displs[..]);
            let mut into = PartitionMut::new(&mut recv[..], &recv_counts[..], &recv_displs[..]);
            self.world.all_to_all_varcount_into(&outgoing, &mut into);
        }
        Ok((0..n)
            .map(|r| {
                let words = &recv[recv_displs[r] as usize..(recv_displs[r] + recv_counts[r]) as usize];
                bytemuck::cast_slice::<u64, u8>(words)[..incoming[r] as usize].to_vec()
            })
            .collect())
    }

    fn all_gather(&self, bytes: &[u8]) -> Result<Vec<Vec<u8>>> {
        let mut lengths = vec![0u64; self.size as usize];
        self.world.all_gather_into(&(bytes.len() as u64), &mut lengths[..]);
        let counts: Vec<Count> = lengths.iter().map(|&l| self.count(l as usize, "gathered bytes")).collect();
        let displs = displacements(&counts);
        let mut all: Vec<u8> = buffer(self.count(lengths.iter().sum::<u64>() as usize, "gathered bytes") as usize);
        {
            let mut into = PartitionMut::new(&mut all[..], &counts[..], &displs[..]);
            self.world.all_gather_varcount_into(&owned(bytes)[..], &mut into);
        }
        Ok(split(&all, &counts, &displs))
    }

    fn gather(&self, bytes: &[u8]) -> Result<Option<Vec<Vec<u8>>>> {
        let root = self.world.process_at_rank(0);
        let length = bytes.len() as u64;
        if self.rank != 0 {
            root.gather_into(&length);
            root.gather_varcount_into(&owned(bytes)[..]);
            return Ok(None);
        }
        let mut lengths = vec![0u64; self.size as usize];
        root.gather_into_root(&length, &mut lengths[..]);
        let counts: Vec<Count> = lengths.iter().map(|&l| self.count(l as usize, "gathered bytes")).collect();
        let displs = displacements(&counts);
        let mut all: Vec<u8> = buffer(self.count(lengths.iter().sum::<u64>() as usize, "gathered bytes") as usize);
        {
            let mut into = PartitionMut::new(&mut all[..], &counts[..], &displs[..]);
            root.gather_varcount_into_root(&owned(bytes)[..], &mut into);
        }
        Ok(Some(split(&all, &counts, &displs)))
    }
}

fn split(all: &[u8], counts: &[Count], displs: &[Count]) -> Vec<Vec<u8>> {
    counts.iter().zip(displs).map(|(&c, &d)| all[d as usize..(d + c) as usize].to_vec()).collect()
}
