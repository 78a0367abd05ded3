use std::os::unix::fs::PermissionsExt;
use std::time::{Duration, Instant};

use super::*;

fn reference(version: &str, model: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures/fmus")
        .join(version)
        .join(format!("{model}.fmu"))
}

fn options() -> fmi::UnpackOptions {
    fmi::UnpackOptions::default()
}

fn names(root: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(root)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Waits (bounded) for the background removals: no `trash-` folder left.
fn trash_emptied(root: &Path) -> bool {
    let deadline = Instant::now() + Duration::from_secs(60);
    while Instant::now() < deadline {
        if !names(root).iter().any(|n| n.starts_with(TRASH)) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

#[test]
fn an_fmu_is_unpacked_once_then_found() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::at(&dir.path().join("cache"), MAX_BYTES).unwrap();
    let fmu = reference("fmi2", "BouncingBall");
    let first = cache.unpack(&fmu, &options()).unwrap();
    assert!(first.filled);
    let again = cache.unpack(&fmu, &options()).unwrap();
    assert!(!again.filled);
    assert_eq!(first.fmu.directory(), again.fmu.directory());
    assert!(again.fmu.binary_path().is_file());
    // A copy under another name is the same FMU.
    let copy = dir.path().join("copy.fmu");
    fs::copy(&fmu, &copy).unwrap();
    assert!(!cache.unpack(&copy, &options()).unwrap().filled);
    let listing = names(cache.root());
    assert_eq!(listing.len(), 1, "{listing:?}");
    assert!(is_key(&listing[0]));
    let mode = fs::metadata(cache.root()).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o700);
}

#[test]
fn concurrent_fills_share_one_entry() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::at(&dir.path().join("cache"), MAX_BYTES).unwrap();
    let fmu = reference("fmi3", "BouncingBall");
    let folders: Vec<PathBuf> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| s.spawn(|| cache.unpack(&fmu, &options()).unwrap()))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap().fmu.directory().to_path_buf())
            .collect()
    });
    assert!(folders.windows(2).all(|w| w[0] == w[1]), "{folders:?}");
    let listing = names(cache.root());
    assert_eq!(
        listing.iter().filter(|n| is_key(n)).count(),
        1,
        "{listing:?}"
    );
    assert!(
        !listing.iter().any(|n| n.starts_with(FILL)),
        "a fill is left: {listing:?}"
    );
}

#[test]
fn the_oldest_entry_not_in_use_is_evicted_beyond_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    // A bound below one FMU: only what is in use stays.
    let cache = Cache::at(&dir.path().join("cache"), 1).unwrap();
    let ball = cache
        .unpack(&reference("fmi2", "BouncingBall"), &options())
        .unwrap();
    let kept = ball.fmu.directory().parent().unwrap().to_path_buf();
    let dahlquist = cache
        .unpack(&reference("fmi2", "Dahlquist"), &options())
        .unwrap();
    assert!(kept.exists(), "an entry in use is never evicted");
    drop(ball);
    let feedthrough = cache
        .unpack(&reference("fmi2", "Feedthrough"), &options())
        .unwrap();
    assert!(!kept.exists(), "the entry no longer in use is evicted");
    assert!(dahlquist.fmu.binary_path().is_file(), "in use: kept");
    assert!(feedthrough.fmu.binary_path().is_file());
    assert!(trash_emptied(cache.root()), "{:?}", names(cache.root()));
}

#[test]
fn a_dead_process_s_fill_and_trash_are_swept_and_live_ones_kept() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::at(&dir.path().join("cache"), MAX_BYTES).unwrap();
    let dead_fill = cache.root().join("fill-4000001-0");
    let dead_trash = cache.root().join("trash-4000002-3");
    let live_fill = cache.root().join("fill-17-0");
    for folder in [&dead_fill, &dead_trash, &live_fill] {
        fs::create_dir_all(folder.join("fmu/resources")).unwrap();
        for k in 0..50 {
            fs::write(folder.join(format!("fmu/resources/{k}")), b"x").unwrap();
        }
    }
    let started = Instant::now();
    cache.sweep(&|pid| pid == 17);
    let swept_in = started.elapsed();
    assert!(!dead_fill.exists() && !dead_trash.exists());
    assert!(live_fill.exists(), "a live process's fill is its own");
    assert!(trash_emptied(cache.root()), "{:?}", names(cache.root()));
    println!("sweep: {swept_in:?} before the removal in the background");
}

#[test]
fn a_cache_folder_others_may_enter_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("cache");
    fs::create_dir(&root).unwrap();
    fs::set_permissions(&root, fs::Permissions::from_mode(0o755)).unwrap();
    let e = Cache::at(&root, MAX_BYTES).unwrap_err();
    assert!(e.to_string().contains("its mode is 755, not 700"), "{e}");
    let link = dir.path().join("link");
    std::os::unix::fs::symlink(&root, &link).unwrap();
    let e = Cache::at(&link, MAX_BYTES).unwrap_err();
    assert!(e.to_string().contains("symbolic link"), "{e}");
}

#[test]
fn a_stop_while_unpacking_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::at(&dir.path().join("cache"), MAX_BYTES).unwrap();
    let stopped = fmi::UnpackOptions {
        interrupted: Some(|| true),
        ..Default::default()
    };
    let e = cache
        .unpack(&reference("fmi3", "Dahlquist"), &stopped)
        .unwrap_err();
    assert!(e.to_string().contains("interrupted"), "{e}");
    assert!(names(cache.root()).is_empty(), "{:?}", names(cache.root()));
}
