//! The bounded job store. Active jobs (queued + running) are capped by the queue length;
//! finished jobs are kept for a TTL and up to a count, then remembered as "gone" (410) for a
//! while longer, then forgotten (404).

use std::collections::{HashMap, VecDeque};
use std::sync::Mutex;
use std::time::{Duration, Instant, SystemTime};

use uuid::Uuid;

use super::pool::Ctl;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JobStatus {
    Queued,
    Running,
    Done,
    Failed,
    Cancelled,
}

impl JobStatus {
    pub fn is_final(self) -> bool {
        matches!(
            self,
            JobStatus::Done | JobStatus::Failed | JobStatus::Cancelled
        )
    }
}

/// A copy of a job's state for answering GET.
#[derive(Clone, Debug)]
pub struct JobView<R, E> {
    pub id: Uuid,
    pub status: JobStatus,
    pub progress: f64,
    pub created_at: SystemTime,
    pub finished_at: Option<SystemTime>,
    pub result: Option<R>,
    pub error: Option<E>,
}

struct Entry<R, E> {
    status: JobStatus,
    ctl: Ctl,
    created_at: SystemTime,
    finished: Option<(Instant, SystemTime)>,
    result: Option<R>,
    error: Option<E>,
}

pub enum Lookup<T> {
    Found(T),
    /// Existed, but expired or was evicted.
    Gone,
    NotFound,
}

#[derive(Debug)]
pub struct QueueFull {
    pub active: usize,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub queued: usize,
    pub running: usize,
    pub done: usize,
    pub failed: usize,
    pub cancelled: usize,
}

struct Inner<R, E> {
    jobs: HashMap<Uuid, Entry<R, E>>,
    /// Finished job ids in finishing order (oldest first), for TTL and count eviction.
    finished_order: VecDeque<Uuid>,
    /// Ids of expired jobs, so GET can say 410 instead of 404; bounded.
    gone: VecDeque<Uuid>,
    active: usize,
    closed: bool,
}

pub struct JobStore<R, E> {
    inner: Mutex<Inner<R, E>>,
    queue_len: usize,
    ttl: Duration,
    max_finished: usize,
}

/// How many expired ids are remembered for 410 answers.
const GONE_MEMORY: usize = 10_000;

impl<R: Clone, E: Clone> JobStore<R, E> {
    pub fn new(queue_len: usize, ttl: Duration, max_finished: usize) -> Self {
        JobStore {
            inner: Mutex::new(Inner {
                jobs: HashMap::new(),
                finished_order: VecDeque::new(),
                gone: VecDeque::new(),
                active: 0,
                closed: false,
            }),
            queue_len,
            ttl,
            max_finished: max_finished.max(1),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner<R, E>> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Accepts a new job in state `queued`, or refuses when the queue is full or the service
    /// is shutting down (then `QueueFull { active: usize::MAX }`).
    pub fn submit(&self) -> Result<(Uuid, Ctl), QueueFull> {
        let mut g = self.lock();
        if g.closed {
            return Err(QueueFull { active: usize::MAX });
        }
        if g.active >= self.queue_len {
            return Err(QueueFull { active: g.active });
        }
        let id = Uuid::now_v7();
        let ctl = Ctl::new();
        g.jobs.insert(
            id,
            Entry {
                status: JobStatus::Queued,
                ctl: ctl.clone(),
                created_at: SystemTime::now(),
                finished: None,
                result: None,
                error: None,
            },
        );
        g.active += 1;
        Ok((id, ctl))
    }

    /// Moves a queued job to running; false if it was cancelled meanwhile.
    pub fn start(&self, id: Uuid) -> bool {
        let mut g = self.lock();
        match g.jobs.get_mut(&id) {
            Some(e) if e.status == JobStatus::Queued => {
                e.status = JobStatus::Running;
                true
            }
            _ => false,
        }
    }

    fn finish_locked(
        g: &mut Inner<R, E>,
        id: Uuid,
        status: JobStatus,
        result: Option<R>,
        error: Option<E>,
    ) {
        let Some(e) = g.jobs.get_mut(&id) else { return };
        if e.status.is_final() {
            // A cancelled job keeps the partial result its work returned after stopping
            // (an optimisation's front so far); its status stays `cancelled`.
            if e.status == JobStatus::Cancelled
                && status == JobStatus::Done
                && e.result.is_none()
                && e.error.is_none()
            {
                e.result = result;
            }
            return;
        }
        e.status = status;
        e.result = result;
        e.error = error;
        e.finished = Some((Instant::now(), SystemTime::now()));
        g.active -= 1;
        g.finished_order.push_back(id);
    }

    /// Records the outcome; ignored if the job already ended (e.g. it was cancelled first).
    pub fn finish(&self, id: Uuid, outcome: Result<R, E>) {
        let mut g = self.lock();
        match outcome {
            Ok(r) => Self::finish_locked(&mut g, id, JobStatus::Done, Some(r), None),
            Err(e) => Self::finish_locked(&mut g, id, JobStatus::Failed, None, Some(e)),
        }
        self.evict_locked(&mut g, Instant::now());
    }

    /// Cancels a queued or running job: the flag stops the calculation, the status is final at
    /// once. Cancelling a finished job changes nothing and returns its view.
    pub fn cancel(&self, id: Uuid, reason: Option<E>) -> Lookup<JobView<R, E>> {
        let mut g = self.lock();
        self.evict_locked(&mut g, Instant::now());
        match g.jobs.get(&id) {
            Some(e) => {
                e.ctl.cancel();
                Self::finish_locked(&mut g, id, JobStatus::Cancelled, None, reason);
            }
            None => return self.missing(&g, id),
        }
        Lookup::Found(view(id, &g.jobs[&id]))
    }

    pub fn get(&self, id: Uuid) -> Lookup<JobView<R, E>> {
        let mut g = self.lock();
        self.evict_locked(&mut g, Instant::now());
        match g.jobs.get(&id) {
            Some(e) => Lookup::Found(view(id, e)),
            None => self.missing(&g, id),
        }
    }

    fn missing<T>(&self, g: &Inner<R, E>, id: Uuid) -> Lookup<T> {
        if g.gone.contains(&id) {
            Lookup::Gone
        } else {
            Lookup::NotFound
        }
    }

    pub fn counts(&self) -> Counts {
        let g = self.lock();
        let mut c = Counts::default();
        for e in g.jobs.values() {
            match e.status {
                JobStatus::Queued => c.queued += 1,
                JobStatus::Running => c.running += 1,
                JobStatus::Done => c.done += 1,
                JobStatus::Failed => c.failed += 1,
                JobStatus::Cancelled => c.cancelled += 1,
            }
        }
        c
    }

    /// Drops expired and surplus finished jobs (call periodically; GET also does).
    pub fn sweep(&self) {
        let mut g = self.lock();
        self.evict_locked(&mut g, Instant::now());
    }

    fn evict_locked(&self, g: &mut Inner<R, E>, now: Instant) {
        while let Some(&id) = g.finished_order.front() {
            let expired = match g.jobs.get(&id).and_then(|e| e.finished) {
                Some((t, _)) => now.duration_since(t) >= self.ttl,
                None => true,
            };
            if !(expired || g.finished_order.len() > self.max_finished) {
                break;
            }
            g.finished_order.pop_front();
            g.jobs.remove(&id);
            g.gone.push_back(id);
            if g.gone.len() > GONE_MEMORY {
                g.gone.pop_front();
            }
        }
    }

    /// Refuses new jobs and cancels every queued and running one with `reason`, so no
    /// accepted job is left without an end. Returns how many were cancelled.
    pub fn close(&self, reason: E) -> usize {
        let mut g = self.lock();
        g.closed = true;
        let active: Vec<Uuid> = g
            .jobs
            .iter()
            .filter(|(_, e)| !e.status.is_final())
            .map(|(id, _)| *id)
            .collect();
        for id in &active {
            if let Some(e) = g.jobs.get(id) {
                e.ctl.cancel();
            }
            Self::finish_locked(
                &mut g,
                *id,
                JobStatus::Cancelled,
                None,
                Some(reason.clone()),
            );
        }
        active.len()
    }
}

fn view<R: Clone, E: Clone>(id: Uuid, e: &Entry<R, E>) -> JobView<R, E> {
    JobView {
        id,
        status: e.status,
        progress: if e.status == JobStatus::Done {
            1.0
        } else {
            e.ctl.progress()
        },
        created_at: e.created_at,
        finished_at: e.finished.map(|f| f.1),
        result: e.result.clone(),
        error: e.error.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Store = JobStore<u32, String>;

    #[test]
    fn queue_bound_counts_only_active_jobs() {
        let s = Store::new(2, Duration::from_secs(60), 10);
        let (a, _) = s.submit().unwrap();
        let (_b, _) = s.submit().unwrap();
        assert_eq!(s.submit().unwrap_err().active, 2);
        s.finish(a, Ok(7));
        assert!(s.submit().is_ok());
    }

    #[test]
    fn lifecycle_and_ttl_gone() {
        let s = Store::new(4, Duration::from_millis(30), 10);
        let (id, _) = s.submit().unwrap();
        assert!(s.start(id));
        s.finish(id, Ok(5));
        match s.get(id) {
            Lookup::Found(v) => {
                assert_eq!(v.status, JobStatus::Done);
                assert_eq!(v.result, Some(5));
                assert_eq!(v.progress, 1.0);
            }
            _ => panic!("job missing"),
        }
        std::thread::sleep(Duration::from_millis(40));
        assert!(matches!(s.get(id), Lookup::Gone));
        assert!(matches!(s.get(Uuid::now_v7()), Lookup::NotFound));
    }

    #[test]
    fn cancel_sets_flag_and_later_finish_keeps_status() {
        let s = Store::new(4, Duration::from_secs(60), 10);
        let (id, ctl) = s.submit().unwrap();
        s.start(id);
        let Lookup::Found(v) = s.cancel(id, None) else {
            panic!()
        };
        assert_eq!(v.status, JobStatus::Cancelled);
        assert!(ctl.is_cancelled());
        // an error after the cancel is dropped
        s.finish(id, Err("stopped".into()));
        let Lookup::Found(v) = s.get(id) else {
            panic!()
        };
        assert_eq!(
            (v.status, v.result, v.error),
            (JobStatus::Cancelled, None, None)
        );
        // a (partial) result the work returned after stopping is kept, still cancelled
        s.finish(id, Ok(1));
        let Lookup::Found(v) = s.get(id) else {
            panic!()
        };
        assert_eq!((v.status, v.result), (JobStatus::Cancelled, Some(1)));
        // and only the first one
        s.finish(id, Ok(2));
        let Lookup::Found(v) = s.get(id) else {
            panic!()
        };
        assert_eq!(v.result, Some(1));
    }

    #[test]
    fn count_bound_evicts_oldest_finished() {
        let s = Store::new(8, Duration::from_secs(60), 2);
        let ids: Vec<_> = (0..3).map(|_| s.submit().unwrap().0).collect();
        for (i, id) in ids.iter().enumerate() {
            s.finish(*id, Ok(i as u32));
        }
        assert!(matches!(s.get(ids[0]), Lookup::Gone));
        assert!(matches!(s.get(ids[2]), Lookup::Found(_)));
    }

    #[test]
    fn close_ends_every_accepted_job() {
        let s = Store::new(8, Duration::from_secs(60), 10);
        let (a, _) = s.submit().unwrap();
        let (b, _) = s.submit().unwrap();
        s.start(b);
        assert_eq!(s.close("shutting down".into()), 2);
        for id in [a, b] {
            let Lookup::Found(v) = s.get(id) else {
                panic!()
            };
            assert_eq!(v.status, JobStatus::Cancelled);
            assert_eq!(v.error.as_deref(), Some("shutting down"));
        }
        assert!(s.submit().is_err());
    }
}
