//! The bounded job store. Active jobs (queued + running) are capped by the queue length;
//! finished jobs are kept for a TTL, up to a count and up to a number of bytes of results
//! (their serialised size, see [`Weigh`]), then remembered as "gone" (410) for a while longer,
//! then forgotten (404). Jobs submitted with an idempotency key are found again by it.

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

/// The bytes a stored value holds (a result's serialised size), for the byte budget.
pub trait Weigh {
    fn weight(&self) -> usize;
}

impl Weigh for u32 {
    fn weight(&self) -> usize {
        4
    }
}

impl Weigh for String {
    fn weight(&self) -> usize {
        self.len()
    }
}

impl Weigh for std::sync::Arc<str> {
    fn weight(&self) -> usize {
        self.len()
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
    /// Who submitted it (a digest of the API token; None without authentication).
    pub owner: Option<String>,
}

struct Entry<R, E> {
    status: JobStatus,
    ctl: Ctl,
    created_at: SystemTime,
    finished: Option<(Instant, SystemTime)>,
    result: Option<R>,
    error: Option<E>,
    /// Bytes counted against the budget (result + error).
    weight: usize,
    /// Idempotency key and the hash of the request it came with.
    key: Option<(String, String)>,
    owner: Option<String>,
}

/// What an idempotency key found.
#[derive(Debug, PartialEq, Eq)]
pub enum KeyMatch {
    /// Not seen (or its job was forgotten).
    New,
    /// The job accepted with this key and the same request.
    Same(Uuid),
    /// The key was used with another request.
    Conflict(Uuid),
}

/// A new job's identity: its id, the idempotency key and request hash, the creation time.
pub struct Accept {
    pub id: Uuid,
    pub key: Option<(String, String)>,
    pub created_at: SystemTime,
    /// Who submitted it (a digest of the API token; None without authentication).
    pub owner: Option<String>,
}

impl Accept {
    pub fn fresh(key: Option<(String, String)>) -> Self {
        Accept {
            id: Uuid::now_v7(),
            key,
            created_at: SystemTime::now(),
            owner: None,
        }
    }

    pub fn owned_by(mut self, owner: Option<String>) -> Self {
        self.owner = owner;
        self
    }
}

/// Why a job was not accepted.
#[derive(Debug)]
pub enum Refused {
    Full(QueueFull),
    /// A job with this idempotency key exists (same request) or conflicts (another request).
    Key(KeyMatch),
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
    /// The owners of the gone jobs that had one, so that only the owner hears 410.
    gone_owners: HashMap<Uuid, String>,
    active: usize,
    closed: bool,
    /// Idempotency key → job id.
    keys: HashMap<String, Uuid>,
    /// Bytes of results and errors held.
    bytes: usize,
    /// Ids dropped since the last [`JobStore::take_evicted`] (to delete from a durable store).
    evicted: Vec<Uuid>,
}

pub struct JobStore<R, E> {
    inner: Mutex<Inner<R, E>>,
    queue_len: usize,
    ttl: Duration,
    max_finished: usize,
    max_bytes: usize,
}

/// How many expired ids are remembered for 410 answers.
const GONE_MEMORY: usize = 10_000;

impl<R: Clone + Weigh, E: Clone + Weigh> JobStore<R, E> {
    pub fn new(queue_len: usize, ttl: Duration, max_finished: usize) -> Self {
        Self::with_bytes(queue_len, ttl, max_finished, usize::MAX)
    }

    /// As [`JobStore::new`], with a budget of `max_bytes` for the results of finished jobs
    /// (the newest finished job is kept even when it alone is larger).
    pub fn with_bytes(
        queue_len: usize,
        ttl: Duration,
        max_finished: usize,
        max_bytes: usize,
    ) -> Self {
        JobStore {
            inner: Mutex::new(Inner {
                jobs: HashMap::new(),
                finished_order: VecDeque::new(),
                gone: VecDeque::new(),
                gone_owners: HashMap::new(),
                active: 0,
                closed: false,
                keys: HashMap::new(),
                bytes: 0,
                evicted: Vec::new(),
            }),
            queue_len,
            ttl,
            max_finished: max_finished.max(1),
            max_bytes,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner<R, E>> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Accepts a new job in state `queued`, or refuses when the queue is full or the service
    /// is shutting down (then `QueueFull { active: usize::MAX }`).
    pub fn submit(&self) -> Result<(Uuid, Ctl), QueueFull> {
        match self.accept(Accept::fresh(None)) {
            Ok(ctl_id) => Ok(ctl_id),
            Err(Refused::Full(f)) => Err(f),
            Err(Refused::Key(_)) => unreachable!("no key given"),
        }
    }

    /// What `key` (with the request hash `hash`) finds.
    pub fn find_key(&self, key: &str, hash: &str) -> KeyMatch {
        let g = self.lock();
        Self::key_match(&g, key, hash)
    }

    fn key_match(g: &Inner<R, E>, key: &str, hash: &str) -> KeyMatch {
        let Some(id) = g.keys.get(key) else {
            return KeyMatch::New;
        };
        match g.jobs.get(id).and_then(|e| e.key.as_ref()) {
            Some((_, h)) if h == hash => KeyMatch::Same(*id),
            Some(_) => KeyMatch::Conflict(*id),
            None => KeyMatch::New,
        }
    }

    /// Accepts a new job with the identity `a` in state `queued` (see [`JobStore::submit`]);
    /// a key already taken is refused with what it found, under the same lock, so two
    /// concurrent submissions with one key give one job.
    pub fn accept(&self, a: Accept) -> Result<(Uuid, Ctl), Refused> {
        let mut g = self.lock();
        if g.closed {
            return Err(Refused::Full(QueueFull { active: usize::MAX }));
        }
        if let Some((k, h)) = &a.key {
            let m = Self::key_match(&g, k, h);
            if m != KeyMatch::New {
                return Err(Refused::Key(m));
            }
        }
        if g.active >= self.queue_len {
            return Err(Refused::Full(QueueFull { active: g.active }));
        }
        Ok(Self::insert_active(&mut g, a, JobStatus::Queued))
    }

    fn insert_active(g: &mut Inner<R, E>, a: Accept, status: JobStatus) -> (Uuid, Ctl) {
        let ctl = Ctl::new();
        if let Some((k, _)) = &a.key {
            g.keys.insert(k.clone(), a.id);
        }
        g.jobs.insert(
            a.id,
            Entry {
                status,
                ctl: ctl.clone(),
                created_at: a.created_at,
                finished: None,
                result: None,
                error: None,
                weight: 0,
                key: a.key,
                owner: a.owner,
            },
        );
        g.active += 1;
        (a.id, ctl)
    }

    /// Puts back a job that was queued or running when the service stopped (start-up), in
    /// state `queued`, over the queue bound if need be.
    pub fn restore_active(&self, a: Accept) -> Ctl {
        let mut g = self.lock();
        Self::insert_active(&mut g, a, JobStatus::Queued).1
    }

    /// Puts back a finished job (start-up); its TTL runs from `finished_at` (wall clock).
    pub fn restore_finished(
        &self,
        a: Accept,
        status: JobStatus,
        finished_at: SystemTime,
        result: Option<R>,
        error: Option<E>,
    ) {
        let now = Instant::now();
        let age = SystemTime::now()
            .duration_since(finished_at)
            .unwrap_or_default();
        let at = now.checked_sub(age).unwrap_or(now);
        let mut g = self.lock();
        let (id, _) = Self::insert_active(&mut g, a, JobStatus::Queued);
        Self::finish_locked(&mut g, id, status, result, error);
        if let Some(e) = g.jobs.get_mut(&id) {
            e.finished = Some((at, finished_at));
        }
        self.evict_locked(&mut g, now);
    }

    /// Ids of jobs dropped (expired or over a bound) since the last call.
    pub fn take_evicted(&self) -> Vec<Uuid> {
        std::mem::take(&mut self.lock().evicted)
    }

    /// Bytes of results and errors held by finished jobs.
    pub fn bytes(&self) -> usize {
        self.lock().bytes
    }

    /// Forgets an accepted job that could not be recorded durably (its 202 is not sent).
    pub fn withdraw(&self, id: Uuid) {
        let mut g = self.lock();
        if let Some(e) = g.jobs.remove(&id) {
            if !e.status.is_final() {
                g.active -= 1;
            }
            if let Some((k, _)) = e.key {
                g.keys.remove(&k);
            }
            g.finished_order.retain(|f| *f != id);
            g.bytes -= e.weight;
        }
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
                let w = result.as_ref().map_or(0, Weigh::weight);
                e.result = result;
                e.weight += w;
                g.bytes += w;
            }
            return;
        }
        let w = result.as_ref().map_or(0, Weigh::weight) + error.as_ref().map_or(0, Weigh::weight);
        e.status = status;
        e.result = result;
        e.error = error;
        e.weight = w;
        e.finished = Some((Instant::now(), SystemTime::now()));
        g.active -= 1;
        g.bytes += w;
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

    /// The owner of a job that is gone (expired or evicted), if it had one.
    pub fn gone_owner(&self, id: Uuid) -> Option<String> {
        self.lock().gone_owners.get(&id).cloned()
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
                Some((t, _)) => now.saturating_duration_since(t) >= self.ttl,
                None => true,
            };
            let over_bytes = g.bytes > self.max_bytes && g.finished_order.len() > 1;
            if !(expired || over_bytes || g.finished_order.len() > self.max_finished) {
                break;
            }
            g.finished_order.pop_front();
            if let Some(e) = g.jobs.remove(&id) {
                g.bytes -= e.weight;
                if let Some((k, _)) = e.key {
                    g.keys.remove(&k);
                }
                if let Some(o) = e.owner {
                    g.gone_owners.insert(id, o);
                }
            }
            g.evicted.push(id);
            g.gone.push_back(id);
            if g.gone.len() > GONE_MEMORY
                && let Some(old) = g.gone.pop_front()
            {
                g.gone_owners.remove(&old);
            }
        }
    }

    /// Refuses new jobs and cancels every queued and running one with `reason`, so no
    /// accepted job is left without an end. Returns how many were cancelled.
    pub fn close(&self, reason: E) -> usize {
        let mut g = self.lock();
        g.closed = true;
        drop(g);
        self.end_all(reason)
    }

    /// Refuses new jobs and stops the work of every queued and running one, leaving their
    /// state as it is (a durable store resumes them at the next start). Returns how many.
    pub fn close_for_restart(&self) -> usize {
        let mut g = self.lock();
        g.closed = true;
        let mut n = 0;
        for e in g.jobs.values().filter(|e| !e.status.is_final()) {
            e.ctl.cancel();
            n += 1;
        }
        n
    }

    fn end_all(&self, reason: E) -> usize {
        let mut g = self.lock();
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

/// A job's state for a durable store: status, finish time, result and error.
pub type Final<R, E> = (JobStatus, SystemTime, Option<R>, Option<E>);

impl<R: Clone + Weigh, E: Clone + Weigh> JobStore<R, E> {
    /// The final state of a finished job, to record durably.
    pub fn final_state(&self, id: Uuid) -> Option<Final<R, E>> {
        let g = self.lock();
        let e = g.jobs.get(&id)?;
        let (_, at) = e.finished?;
        Some((e.status, at, e.result.clone(), e.error.clone()))
    }

    /// Whether the service is shutting down (no new jobs).
    pub fn is_closed(&self) -> bool {
        self.lock().closed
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
        owner: e.owner.clone(),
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

    fn keyed(k: &str, h: &str) -> Accept {
        Accept::fresh(Some((k.into(), h.into())))
    }

    #[test]
    fn an_idempotency_key_finds_its_job_until_the_job_is_dropped() {
        let s = Store::new(8, Duration::from_secs(60), 1);
        let (a, _) = s.accept(keyed("k", "h1")).unwrap();
        assert_eq!(s.find_key("k", "h1"), KeyMatch::Same(a));
        assert_eq!(s.find_key("k", "h2"), KeyMatch::Conflict(a));
        assert_eq!(s.find_key("other", "h1"), KeyMatch::New);
        assert!(matches!(
            s.accept(keyed("k", "h1")),
            Err(Refused::Key(KeyMatch::Same(id))) if id == a
        ));
        assert!(matches!(
            s.accept(keyed("k", "h2")),
            Err(Refused::Key(KeyMatch::Conflict(_)))
        ));
        s.finish(a, Ok(1));
        // a second finished job pushes the first out (count bound 1): its key is free again
        let (b, _) = s.submit().unwrap();
        s.finish(b, Ok(2));
        assert_eq!(s.find_key("k", "h1"), KeyMatch::New);
        assert_eq!(s.take_evicted(), vec![a]);
        assert!(s.take_evicted().is_empty());
    }

    #[test]
    fn withdraw_frees_the_slot_and_the_key() {
        let s = Store::new(1, Duration::from_secs(60), 10);
        let (a, _) = s.accept(keyed("k", "h")).unwrap();
        assert!(s.submit().is_err());
        s.withdraw(a);
        assert!(matches!(s.get(a), Lookup::NotFound));
        assert_eq!(s.find_key("k", "h"), KeyMatch::New);
        assert!(s.submit().is_ok());
    }

    #[test]
    fn byte_budget_drops_the_oldest_results_but_keeps_the_newest() {
        let s = JobStore::<String, String>::with_bytes(8, Duration::from_secs(60), 100, 10);
        let ids: Vec<_> = (0..3).map(|_| s.submit().unwrap().0).collect();
        s.finish(ids[0], Ok("aaaa".into()));
        s.finish(ids[1], Ok("bbbb".into()));
        assert_eq!(s.bytes(), 8);
        s.finish(ids[2], Ok("cccccccccccc".into())); // 12 bytes alone: over the budget
        assert!(matches!(s.get(ids[0]), Lookup::Gone));
        assert!(matches!(s.get(ids[1]), Lookup::Gone));
        assert!(matches!(s.get(ids[2]), Lookup::Found(_)));
        assert_eq!(s.bytes(), 12);
        // errors count too
        let (e, _) = s.submit().unwrap();
        s.finish(e, Err("bad".into()));
        assert_eq!(s.bytes(), 3);
    }

    #[test]
    fn restored_jobs_keep_their_state_and_their_ttl_runs_from_the_finish_time() {
        let s = Store::new(1, Duration::from_secs(60), 10);
        let old = Accept::fresh(None);
        let old_id = old.id;
        s.restore_finished(
            old,
            JobStatus::Done,
            SystemTime::now() - Duration::from_secs(120),
            Some(3),
            None,
        );
        assert!(matches!(s.get(old_id), Lookup::Gone));
        let recent = keyed("k", "h");
        let recent_id = recent.id;
        s.restore_finished(
            recent,
            JobStatus::Failed,
            SystemTime::now() - Duration::from_secs(10),
            None,
            Some("why".into()),
        );
        let Lookup::Found(v) = s.get(recent_id) else {
            panic!()
        };
        assert_eq!(
            (v.status, v.error.as_deref()),
            (JobStatus::Failed, Some("why"))
        );
        assert_eq!(s.find_key("k", "h"), KeyMatch::Same(recent_id));
        // active jobs come back queued, over the queue bound if need be
        let q1 = Accept::fresh(None);
        let q1_id = q1.id;
        s.restore_active(q1);
        s.restore_active(Accept::fresh(None));
        let Lookup::Found(v) = s.get(q1_id) else {
            panic!()
        };
        assert_eq!(v.status, JobStatus::Queued);
        assert_eq!(s.counts().queued, 2);
        assert!(s.submit().is_err());
    }

    #[test]
    fn close_for_restart_stops_the_work_but_keeps_the_state() {
        let s = Store::new(8, Duration::from_secs(60), 10);
        let (a, ctl) = s.submit().unwrap();
        s.start(a);
        assert_eq!(s.close_for_restart(), 1);
        assert!(ctl.is_cancelled());
        assert!(s.is_closed());
        let Lookup::Found(v) = s.get(a) else { panic!() };
        assert_eq!(v.status, JobStatus::Running);
        assert!(s.submit().is_err());
    }
}
