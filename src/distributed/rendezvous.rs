//! Meeting by key: each rank offers items under keys (a face by its corners' global ids, a point by
//! its id); items with equal keys, from any ranks, meet on one rank (the key's hash picks it), which
//! answers each of them; the answers go back to the ranks that offered them. Two all-to-alls, bytes
//! proportional to the items: how ranks find their shared faces, edges and points without any rank
//! holding the whole mesh.

use super::comm::Comm;
use crate::{Error, Result};
use bytemuck::Pod;
use std::hash::Hasher;

/// The rank that answers for `key`: a hash of its bytes (the same on every rank: SipHash with fixed
/// keys), modulo the ranks.
fn meeting_rank<K: Pod>(key: &K, ranks: u32) -> u32 {
    let mut h = std::hash::DefaultHasher::new();
    h.write(bytemuck::bytes_of(key));
    (h.finish() % ranks as u64) as u32
}

/// Offer `items`; `answer` is called once per distinct key with that key's items from every rank,
/// as (offering rank, payload) in rank order (a rank's own items in its order), and returns one
/// reply per item, in the same order. The replies to this rank's items, in their order.
pub fn rendezvous<K, P, R>(comm: &dyn Comm, items: &[(K, P)], answer: impl Fn(&K, &[(u32, P)]) -> Vec<R>) -> Result<Vec<R>>
where
    K: Pod + Ord,
    P: Pod,
    R: Pod,
{
    let ranks = comm.size();
    let mut outgoing: Vec<Vec<u8>> = vec![Vec::new(); ranks as usize];
    // Where each item went: its meeting rank and its place in that message.
    let mut sent: Vec<(u32, u32)> = Vec::with_capacity(items.len());
    let mut counts = vec![0u32; ranks as usize];
    for (key, payload) in items {
        let to = meeting_rank(key, ranks);
        outgoing[to as usize].extend_from_slice(bytemuck::bytes_of(key));
        outgoing[to as usize].extend_from_slice(bytemuck::bytes_of(payload));
        sent.push((to, counts[to as usize]));
        counts[to as usize] += 1;
    }
    let incoming = comm.all_to_all(outgoing)?;
    let record = std::mem::size_of::<K>() + std::mem::size_of::<P>();
    // (key, sender, place in the sender's message, payload), grouped by key.
    let mut met: Vec<(K, u32, u32, P)> = Vec::new();
    for (from, message) in incoming.iter().enumerate() {
        if message.len() % record.max(1) != 0 {
            return Err(Error::Rank { rank: from as u32, message: format!("sent {} bytes, not a whole number of {record}-byte items", message.len()) });
        }
        for (i, r) in message.chunks_exact(record.max(1)).enumerate() {
            let (k, p) = r.split_at(std::mem::size_of::<K>());
            met.push((bytemuck::pod_read_unaligned(k), from as u32, i as u32, bytemuck::pod_read_unaligned(p)));
        }
    }
    met.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut replies: Vec<Vec<R>> = incoming.iter().map(|m| vec![R::zeroed(); m.len() / record.max(1)]).collect();
    for group in met.chunk_by(|a, b| a.0 == b.0) {
        let offers: Vec<(u32, P)> = group.iter().map(|m| (m.1, m.3)).collect();
        let answers = answer(&group[0].0, &offers);
        assert_eq!(answers.len(), group.len(), "one answer per item");
        for (m, a) in group.iter().zip(answers) {
            replies[m.1 as usize][m.2 as usize] = a;
        }
    }
    let back = comm.all_to_all(replies.into_iter().map(|r| bytemuck::cast_slice(&r).to_vec()).collect())?;
    let size = std::mem::size_of::<R>();
    sent.iter()
        .map(|&(to, i)| {
            let at = i as usize * size;
            back[to as usize].get(at..at + size).map(bytemuck::pod_read_unaligned).ok_or_else(|| Error::Rank { rank: to, message: format!("answered {} bytes, short of item {i}", back[to as usize].len()) })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::comm::{Comm, LocalComm};
    use super::*;

    /// Each rank offers keys 0..10 shifted by its rank; the answer is how many ranks offered the key.
    #[test]
    fn equal_keys_from_every_rank_meet_and_are_answered() {
        let out = LocalComm::run(3, |c| {
            let items: Vec<([u64; 2], u32)> = (0..10u64).map(|k| ([k + c.rank() as u64, 7], c.rank())).collect();
            rendezvous(c, &items, |_, offers| {
                assert!(offers.windows(2).all(|w| w[0].0 < w[1].0), "in rank order");
                vec![offers.len() as u32; offers.len()]
            })
            .unwrap()
        });
        for (rank, replies) in out.iter().enumerate() {
            let expected: Vec<u32> = (0..10u64).map(|k| k + rank as u64).map(|k| (0..3).filter(|r| k >= *r && k < r + 10).count() as u32).collect();
            assert_eq!(replies, &expected, "rank {rank}");
        }
    }
}
