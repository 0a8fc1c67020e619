//! An ordered parallel map for readers: one thread produces jobs (reads the file), up to four
//! workers turn them into results (parse, decompress, decode), and the calling thread consumes
//! the results in the order the jobs were produced while the next ones are read and worked on.
//!
//! Not rayon: the consumer is the caller's (not `Send`) and must run beside the workers; a
//! fork–join batch measured 1.4× slower on a 10⁶-row CSV, and blocking a pool worker on a
//! result could deadlock a one-thread pool. Channels of twice the worker count bound the jobs
//! and results in flight, so memory does not grow with the input.

use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::sync::mpsc::sync_channel;
use std::sync::{Arc, Mutex};

/// Run `produce` on a thread of its own, handing each job to `send` (which returns `false`
/// once the consumer has stopped: then return), `work` on up to four workers, and `consume` on
/// the calling thread for each result in job order. The first error of `consume` or of a
/// result stops everything and is returned; otherwise an error of `produce`.
///
/// # Errors
/// The first error of a worked job or of `consume`, else `produce`'s; `what` names the input
/// if the producing thread panics.
pub(crate) fn ordered<J: Send, R: Send>(
    what: &str,
    produce: impl FnOnce(&mut dyn FnMut(J) -> bool) -> Result<()> + Send,
    work: impl Fn(J) -> Result<R> + Sync,
    consume: &mut dyn FnMut(R) -> Result<()>,
) -> Result<()> {
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 4);
    std::thread::scope(|scope| -> Result<()> {
        let (job_tx, job_rx) = sync_channel::<(usize, J)>(2 * workers);
        let job_rx = Arc::new(Mutex::new(job_rx));
        let (done_tx, done_rx) = sync_channel::<(usize, Result<R>)>(2 * workers);
        let producer = scope.spawn(move || {
            let mut index = 0usize;
            produce(&mut |job| {
                let sent = job_tx.send((index, job)).is_ok();
                index += 1;
                sent
            })
        });
        let work = &work;
        let mut pool = Vec::new();
        for _ in 0..workers {
            let rx = Arc::clone(&job_rx);
            let tx = done_tx.clone();
            pool.push(scope.spawn(move || {
                loop {
                    let job = rx.lock().expect("no worker panics while holding the lock").recv();
                    let Ok((index, job)) = job else { break };
                    if tx.send((index, work(job))).is_err() {
                        break;
                    }
                }
            }));
        }
        // only the workers hold the job receiver: once they stop (the consumer stopped early),
        // the producer's send fails instead of blocking on a full channel for ever
        drop(job_rx);
        drop(done_tx);
        let mut waiting: BTreeMap<usize, Result<R>> = BTreeMap::new();
        let (mut next, mut outcome) = (0usize, Ok(()));
        'consume: for (index, result) in done_rx.iter() {
            waiting.insert(index, result);
            while let Some(result) = waiting.remove(&next) {
                next += 1;
                if let Err(e) = result.and_then(&mut *consume) {
                    outcome = Err(e);
                    break 'consume;
                }
            }
        }
        drop(done_rx); // unblocks workers and producer if we stopped early
        for w in pool {
            let _ = w.join();
        }
        let produced =
            producer.join().unwrap_or_else(|_| Err(Error::data(format!("{what}: reader thread failed"))));
        outcome.and(produced)
    })
}
