//! The fuzz run CI makes (`cargo test --release --workspace` includes it): mutated fixtures
//! through every loader and command entry point in-process, asserting no panic, no case
//! beyond the allocation limit, and rejections that name the file and the field.
//! See the crate documentation for the environment variables.

use std::alloc::{GlobalAlloc, Layout, System};
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use sfc_fuzz::targets::{Context, Kind, Verdict};

/// Most bytes all cases running at once may hold live: the 2 GiB per case. A
/// request beyond it is refused (the process then aborts, after the allocator has printed
/// the cases that were running).
const LIMIT: usize = 2 << 30;

/// The system allocator, counting live bytes and their peak, refusing to go beyond LIMIT.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// The case each worker runs (u64::MAX: none), printed when LIMIT is hit.
static RUNNING: [AtomicU64; 8] = [const { AtomicU64::new(u64::MAX) }; 8];
static OVER: AtomicBool = AtomicBool::new(false);
/// When each worker started its case (ms since the run's start).
static STARTED_MS: [AtomicU64; 8] = [const { AtomicU64::new(0) }; 8];

/// Longest a case may run (the 20 s per case).
const CASE_SECONDS: u64 = 20;

fn write_stderr(bytes: &[u8]) {
    use std::io::Write;
    let _ = std::io::stderr().write_all(bytes);
}

/// Formats `n` in decimal into `buf` without allocating.
fn decimal(mut n: u64, buf: &mut [u8; 20]) -> &[u8] {
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            return &buf[i..];
        }
    }
}

/// Reports (once) a request of `size` bytes that would take the live total beyond LIMIT,
/// with the cases running; the allocation then fails and the process aborts.
fn over_limit(size: usize) {
    if !OVER.swap(true, Ordering::Relaxed) {
        let mut buf = [0u8; 20];
        write_stderr(b"\nfuzz: a request of ");
        write_stderr(decimal(size as u64, &mut buf));
        write_stderr(
            b" bytes takes the live allocations beyond the limit of 2 GiB; cases running:",
        );
        for r in &RUNNING {
            let c = r.load(Ordering::Relaxed);
            if c != u64::MAX {
                write_stderr(b" ");
                write_stderr(decimal(c, &mut buf));
            }
        }
        write_stderr(b" (rerun one with SFC_FUZZ_CASE=N)\n");
    }
}

/// Counts `grow` more live bytes for a request of `size` bytes, unless that passes [`LIMIT`]:
/// then the count is left as it was, the request is reported, and the answer is false.
fn reserve(grow: usize, size: usize) -> bool {
    let live = LIVE.fetch_add(grow, Ordering::Relaxed) + grow;
    if live > LIMIT {
        LIVE.fetch_sub(grow, Ordering::Relaxed);
        over_limit(size);
        return false;
    }
    PEAK.fetch_max(live, Ordering::Relaxed);
    true
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if !reserve(layout.size(), layout.size()) {
            return std::ptr::null_mut();
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let old = layout.size();
        if new_size > old {
            if !reserve(new_size - old, new_size) {
                return std::ptr::null_mut();
            }
        } else {
            LIVE.fetch_sub(old - new_size, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    match std::env::var(name) {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("{name}={v:?}: not a number")),
        Err(_) => default,
    }
}

/// A failure of one case, with what reproduces it.
struct Failure {
    case: u64,
    seed_doc: String,
    what: String,
}

#[derive(Default)]
struct Tally {
    accepted: u64,
    rejected: u64,
    by_kind: [u64; 5],
    secs_by_kind: [f64; 5],
}

fn kind_index(k: Kind) -> usize {
    match k {
        Kind::Controller => 0,
        Kind::Scenario => 1,
        Kind::Tuning => 2,
        Kind::Checkpoint => 3,
        Kind::Arm => 4,
    }
}

/// The name a case's document goes by in errors.
fn source_name(case: u64) -> String {
    format!("fuzz-case-{case}.json")
}

/// Checks one rejection: it names the file, and the field if the text is a JSON object.
fn check_rejection(
    text: &str,
    source: &str,
    r: &sfc_fuzz::targets::Rejection,
) -> Result<(), String> {
    if !r.message.contains(source) {
        return Err(format!(
            "the rejection does not name the file: {}",
            r.message
        ));
    }
    let parsed_object = sfc_json::parse(text).is_ok_and(|v| v.is_object());
    if parsed_object {
        match &r.field {
            Some(f) if f.is_empty() => {
                return Err(format!(
                    "the document parses as a JSON object, but the rejection names no field: {}",
                    r.message
                ))
            }
            _ => {}
        }
    }
    Ok(())
}

/// Runs case `case`; Err: why it failed.
fn run_case(ctx: &Context, seed: u64, case: u64, tally: &mut Tally) -> Result<(), String> {
    let c = sfc_fuzz::make_case(ctx, seed, case);
    let s = &ctx.seeds[c.seed];
    let source = source_name(case);
    let t0 = Instant::now();
    let verdict =
        std::panic::catch_unwind(AssertUnwindSafe(|| ctx.run(s, &c.text, &source, c.depth)))
            .map_err(|p| {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                format!("panic: {msg}")
            })?;
    tally.by_kind[kind_index(s.kind)] += 1;
    tally.secs_by_kind[kind_index(s.kind)] += t0.elapsed().as_secs_f64();
    match verdict {
        Verdict::Accepted => tally.accepted += 1,
        Verdict::Rejected(r) => {
            tally.rejected += 1;
            check_rejection(&c.text, &source, &r)?;
        }
    }
    Ok(())
}

#[test]
fn mutated_documents_never_panic_stay_within_memory_and_name_file_and_field() {
    let cases: u64 = env("SFC_FUZZ_CASES", 100_000);
    let seed: u64 = env("SFC_FUZZ_SEED", 12);
    let threads: usize = env::<usize>("SFC_FUZZ_THREADS", 2).clamp(1, RUNNING.len());
    let scratch = tempfile::tempdir().unwrap();
    let ctx = Context::new(scratch.path());
    // Caught panics are failures reported below with their case; keep their default
    // message short.
    let only: Option<u64> = std::env::var("SFC_FUZZ_CASE")
        .ok()
        .map(|v| v.parse().unwrap());
    if let Some(case) = only {
        let c = sfc_fuzz::make_case(&ctx, seed, case);
        let s = &ctx.seeds[c.seed];
        eprintln!(
            "case {case} of seed {seed}: a mutation of {} ({:?}, depth {}):\n{}",
            s.name,
            s.kind,
            c.depth,
            if c.text.len() > 20_000 {
                &c.text[..c.text.floor_char_boundary_compat(20_000)]
            } else {
                &c.text
            }
        );
        if let Ok(path) = std::env::var("SFC_FUZZ_OUT") {
            std::fs::write(&path, &c.text).unwrap();
            eprintln!("(the whole document is in {path})");
        }
        let mut tally = Tally::default();
        RUNNING[0].store(case, Ordering::Relaxed);
        let r = run_case(&ctx, seed, case, &mut tally);
        eprintln!("result: {r:?}");
        assert!(r.is_ok());
        return;
    }
    let t0 = Instant::now();
    let next = AtomicU64::new(0);
    let failures: Mutex<Vec<Failure>> = Mutex::new(Vec::new());
    let tallies: Mutex<Vec<Tally>> = Mutex::new(Vec::new());
    let slow: Mutex<Vec<u64>> = Mutex::new(Vec::new());
    let done = AtomicBool::new(false);
    std::thread::scope(|sc| {
        // The watchdog: a case running longer than CASE_SECONDS is a failure (a hang).
        let (slow, done) = (&slow, &done);
        sc.spawn(move || {
            while !done.load(Ordering::Relaxed) {
                std::thread::sleep(std::time::Duration::from_millis(200));
                let now = t0.elapsed().as_millis() as u64;
                for w in 0..threads {
                    let case = RUNNING[w].load(Ordering::Relaxed);
                    let since = STARTED_MS[w].load(Ordering::Relaxed);
                    if case != u64::MAX && now.saturating_sub(since) > CASE_SECONDS * 1000 {
                        let mut s = slow.lock().unwrap();
                        if !s.contains(&case) {
                            eprintln!(
                                "fuzz: case {case} has run for more than {CASE_SECONDS} s \
                                 (reproduce: SFC_FUZZ_SEED={seed} SFC_FUZZ_CASE={case})"
                            );
                            s.push(case);
                        }
                        // A case that does not end at all would hang the test: fail it.
                        if now.saturating_sub(since) > 6 * CASE_SECONDS * 1000 {
                            eprintln!(
                                "fuzz: case {case} has run for {} s: giving up (a hang)",
                                6 * CASE_SECONDS
                            );
                            std::process::exit(101);
                        }
                    }
                }
            }
        });
        let workers: Vec<_> = (0..threads)
            .map(|w| {
                let (ctx, next, failures, tallies) = (&ctx, &next, &failures, &tallies);
                sc.spawn(move || {
                    let mut tally = Tally::default();
                    loop {
                        let case = next.fetch_add(1, Ordering::Relaxed);
                        if case >= cases {
                            break;
                        }
                        STARTED_MS[w].store(t0.elapsed().as_millis() as u64, Ordering::Relaxed);
                        RUNNING[w].store(case, Ordering::Relaxed);
                        if let Err(what) = run_case(ctx, seed, case, &mut tally) {
                            let c = sfc_fuzz::make_case(ctx, seed, case);
                            failures.lock().unwrap().push(Failure {
                                case,
                                seed_doc: ctx.seeds[c.seed].name.clone(),
                                what,
                            });
                        }
                        RUNNING[w].store(u64::MAX, Ordering::Relaxed);
                    }
                    tallies.lock().unwrap().push(tally);
                })
            })
            .collect();
        for h in workers {
            let _ = h.join();
        }
        done.store(true, Ordering::Relaxed);
    });
    let secs = t0.elapsed().as_secs_f64();
    let tallies = tallies.into_inner().unwrap();
    let sum = |f: fn(&Tally) -> u64| tallies.iter().map(f).sum::<u64>();
    let (accepted, rejected) = (sum(|t| t.accepted), sum(|t| t.rejected));
    let kinds: Vec<u64> = (0..5)
        .map(|k| tallies.iter().map(|t| t.by_kind[k]).sum())
        .collect();
    let kind_secs: Vec<f64> = (0..5)
        .map(|k| tallies.iter().map(|t| t.secs_by_kind[k]).sum())
        .collect();
    eprintln!(
        "fuzz: seed {seed}: {cases} documents in {secs:.1} s on {threads} thread(s) \
         ({accepted} accepted, {rejected} rejected; documents (seconds): controller {} ({:.1}), \
         scenario {} ({:.1}), tuning {} ({:.1}), checkpoint {} ({:.1}), arm {} ({:.1})); peak \
         live allocation {:.1} MiB; {} seed documents",
        kinds[0],
        kind_secs[0],
        kinds[1],
        kind_secs[1],
        kinds[2],
        kind_secs[2],
        kinds[3],
        kind_secs[3],
        kinds[4],
        kind_secs[4],
        PEAK.load(Ordering::Relaxed) as f64 / (1 << 20) as f64,
        ctx.seeds.len()
    );
    let mut failures = failures.into_inner().unwrap();
    failures.sort_by_key(|f| f.case);
    for f in failures.iter().take(30) {
        eprintln!(
            "FAILED case {} (a mutation of {}): {}\n  reproduce: SFC_FUZZ_SEED={seed} SFC_FUZZ_CASE={} \
             cargo test --release -p sfc-fuzz --test fuzz -- --nocapture",
            f.case, f.seed_doc, f.what, f.case
        );
    }
    assert!(
        !OVER.load(Ordering::Relaxed),
        "a case went beyond the allocation limit"
    );
    let slow = slow.into_inner().unwrap();
    assert!(
        slow.is_empty(),
        "cases ran longer than {CASE_SECONDS} s: {slow:?}"
    );
    assert!(
        failures.is_empty(),
        "{} of {cases} cases failed",
        failures.len()
    );
}

/// `str::floor_char_boundary` is unstable; the same for printing a prefix.
trait FloorCharBoundary {
    fn floor_char_boundary_compat(&self, i: usize) -> usize;
}

impl FloorCharBoundary for String {
    fn floor_char_boundary_compat(&self, mut i: usize) -> usize {
        while !self.is_char_boundary(i) {
            i -= 1;
        }
        i
    }
}
