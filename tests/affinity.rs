//! The render pool runs one worker per CPU (`wavetrace::render::thread_pool`):
//! with at least as many allowed CPUs as threads, each worker may run on one
//! CPU only, and no two share one.

#[cfg(target_os = "linux")]
fn cpus_of_this_thread() -> Vec<usize> {
    // SAFETY: `set` is a plain bit set the call fills; 0 is this thread.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    assert_eq!(unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) }, 0);
    (0..libc::CPU_SETSIZE as usize).filter(|&c| unsafe { libc::CPU_ISSET(c, &set) }).collect()
}

#[cfg(target_os = "linux")]
#[test]
fn each_worker_has_its_own_cpu() {
    let allowed = cpus_of_this_thread();
    if allowed.len() < 2 {
        eprintln!("one CPU allowed: nothing to pin");
        return;
    }
    let pool = wavetrace::render::thread_pool(2);
    let per_worker = pool.broadcast(|_| cpus_of_this_thread());
    for cpus in &per_worker {
        assert_eq!(cpus.len(), 1, "a worker may run on {cpus:?}");
        assert!(allowed.contains(&cpus[0]), "pinned to {cpus:?}, outside {allowed:?}");
    }
    assert_ne!(per_worker[0], per_worker[1], "both workers on one CPU");
    // The test thread itself keeps its CPUs.
    assert_eq!(cpus_of_this_thread(), allowed);
}
