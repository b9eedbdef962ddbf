//! What a distributed render asks of its ranks' communicator: rank and size, a personalised
//! all-to-all, an all-gather and a gather to rank 0, all of bytes. MPI provides it under `mpiexec`
//! (`distributed::mpi`); `LocalComm` provides it between threads of one process, so every step of a
//! distributed render is tested in the ordinary test suite, and MPI only carries the bytes.

use crate::{Error, Result};
use std::sync::{Arc, Barrier, Mutex};

/// A group of ranks that exchange bytes. Every call is collective: all ranks make it, in the same
/// order.
pub trait Comm {
    fn rank(&self) -> u32;
    fn size(&self) -> u32;
    /// Send `to[r]` to rank r (one message per rank, this one included); the messages every rank
    /// sent this one, by sender.
    fn all_to_all(&self, to: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>>;
    /// Every rank's `bytes`, by rank, on every rank.
    fn all_gather(&self, bytes: &[u8]) -> Result<Vec<Vec<u8>>>;
    /// Every rank's `bytes`, by rank, on rank 0; None elsewhere.
    fn gather(&self, bytes: &[u8]) -> Result<Option<Vec<Vec<u8>>>>;
}

/// Reductions and agreement on top of `Comm`.
pub trait CommExt: Comm {
    /// The sum over ranks of each of `values`, on every rank (added in rank order, so every rank
    /// gets the same bits).
    fn sum(&self, values: &[f64]) -> Result<Vec<f64>> {
        self.fold(values, |a, b| a + b)
    }

    fn min(&self, values: &[f64]) -> Result<Vec<f64>> {
        self.fold(values, f64::min)
    }

    fn max(&self, values: &[f64]) -> Result<Vec<f64>> {
        self.fold(values, f64::max)
    }

    fn fold(&self, values: &[f64], f: impl Fn(f64, f64) -> f64) -> Result<Vec<f64>> {
        let all = self.all_gather(bytemuck::cast_slice(values))?;
        let mut out = values.to_vec();
        for (i, v) in out.iter_mut().enumerate() {
            *v = all.iter().map(|b| bytemuck::pod_read_unaligned::<f64>(&b[8 * i..8 * i + 8])).reduce(&f).expect("at least one rank");
        }
        Ok(out)
    }

    /// Every rank's outcome of a step that may fail on some ranks: the value where every rank
    /// succeeded, else on every rank the first failure (by rank) as `Error::Rank`, so all ranks
    /// end together instead of some waiting for the others in the next exchange.
    fn agree<T>(&self, outcome: Result<T>) -> Result<T> {
        let message = match &outcome {
            Ok(_) => String::new(),
            Err(e) => format!("{e:#}"),
        };
        let all = self.all_gather(message.as_bytes())?;
        match all.iter().position(|m| !m.is_empty()) {
            None => outcome,
            Some(rank) => match outcome {
                Err(e @ Error::Rank { .. }) => Err(e),
                // The same failure everywhere (an option no rank can render) is nobody's in particular.
                Err(e) if all.iter().all(|m| *m == all[rank]) => Err(e),
                _ => Err(Error::Rank { rank: rank as u32, message: String::from_utf8_lossy(&all[rank]).into_owned() }),
            },
        }
    }
}

impl<C: Comm + ?Sized> CommExt for C {}

/// An all-to-all's messages, one per rank, or an error saying how many there are.
pub(super) fn one_message_per_rank(comm: &dyn Comm, to: &[Vec<u8>]) -> Result<()> {
    if to.len() != comm.size() as usize {
        return Err(Error::Usage(format!("rank {} sent {} messages to {} ranks", comm.rank(), to.len(), comm.size())));
    }
    Ok(())
}

/// One process's own communicator: rank 0 of 1.
pub struct Single;

impl Comm for Single {
    fn rank(&self) -> u32 {
        0
    }
    fn size(&self) -> u32 {
        1
    }
    fn all_to_all(&self, to: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>> {
        Ok(to)
    }
    fn all_gather(&self, bytes: &[u8]) -> Result<Vec<Vec<u8>>> {
        Ok(vec![bytes.to_vec()])
    }
    fn gather(&self, bytes: &[u8]) -> Result<Option<Vec<Vec<u8>>>> {
        Ok(Some(vec![bytes.to_vec()]))
    }
}

/// Ranks as threads of one process: what the tests run a distributed render on.
pub struct LocalComm {
    rank: u32,
    size: u32,
    shared: Arc<Mailboxes>,
}

/// `slots[to][from]`, filled by senders between two waits on the barrier.
struct Mailboxes {
    slots: Mutex<Vec<Vec<Vec<u8>>>>,
    barrier: Barrier,
}

impl LocalComm {
    /// `n` ranks, one for each thread that will use it.
    pub fn group(n: u32) -> Vec<LocalComm> {
        let shared = Arc::new(Mailboxes { slots: Mutex::new(vec![vec![Vec::new(); n as usize]; n as usize]), barrier: Barrier::new(n as usize) });
        (0..n).map(|rank| LocalComm { rank, size: n, shared: shared.clone() }).collect()
    }

    /// Run `f` on `n` ranks, each on its own thread; each rank's result, by rank.
    pub fn run<T: Send>(n: u32, f: impl Fn(&LocalComm) -> T + Sync) -> Vec<T> {
        let comms = LocalComm::group(n);
        std::thread::scope(|s| {
            let handles: Vec<_> = comms.iter().map(|c| s.spawn(|| f(c))).collect();
            handles.into_iter().map(|h| h.join().expect("a rank's thread panicked")).collect()
        })
    }
}

impl Comm for LocalComm {
    fn rank(&self) -> u32 {
        self.rank
    }

    fn size(&self) -> u32 {
        self.size
    }

    fn all_to_all(&self, to: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>> {
        one_message_per_rank(self, &to)?;
        {
            let mut slots = self.shared.slots.lock().unwrap_or_else(|p| p.into_inner());
            for (dest, message) in to.into_iter().enumerate() {
                slots[dest][self.rank as usize] = message;
            }
        }
        self.shared.barrier.wait();
        let received = std::mem::replace(&mut self.shared.slots.lock().unwrap_or_else(|p| p.into_inner())[self.rank as usize], vec![Vec::new(); self.size as usize]);
        // Nobody writes the next round's messages before everyone has taken this round's.
        self.shared.barrier.wait();
        Ok(received)
    }

    fn all_gather(&self, bytes: &[u8]) -> Result<Vec<Vec<u8>>> {
        self.all_to_all(vec![bytes.to_vec(); self.size() as usize])
    }

    fn gather(&self, bytes: &[u8]) -> Result<Option<Vec<Vec<u8>>>> {
        let to = (0..self.size()).map(|r| if r == 0 { bytes.to_vec() } else { Vec::new() }).collect();
        let received = self.all_to_all(to)?;
        Ok((self.rank == 0).then_some(received))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_ranks_exchange_reduce_and_agree() {
        let out = LocalComm::run(3, |c| {
            let r = c.rank() as u8;
            let got = c.all_to_all((0..3).map(|to| vec![r, to as u8]).collect()).unwrap();
            assert_eq!(got, (0..3).map(|from| vec![from as u8, r]).collect::<Vec<_>>());
            let sums = c.sum(&[r as f64, 1.0]).unwrap();
            let gathered = c.gather(&[r; 2]).unwrap();
            let agreed = c.agree(if r == 1 { Err(Error::Usage("piece x is bad".into())) } else { Ok(r) });
            (sums, gathered, agreed.map_err(|e| e.to_string()))
        });
        for (rank, (sums, gathered, agreed)) in out.into_iter().enumerate() {
            assert_eq!(sums, vec![3.0, 3.0]);
            assert_eq!(gathered.is_some(), rank == 0);
            assert_eq!(agreed, Err("rank 1: piece x is bad".to_string()));
        }
    }
}
