//! What a front end's interrupt handler can clean up. Its own test binary: the list of staged
//! files is process-wide, and removing it would break other tests' writes running alongside.

use delmesh::io::{remove_staged_temporaries, stage, WriteError, WriteOptions};
use std::io::Write;

fn temporaries(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".tmp"))
        .collect()
}

#[test]
fn staged_files_not_in_place_are_removed_and_no_others() {
    let dir = tempfile::tempdir().expect("tempdir");
    let opts = WriteOptions::default();
    let body = |w: &mut std::io::BufWriter<&mut std::fs::File>| w.write_all(b"{}\n");
    // Written and in place: no longer pending.
    stage(&dir.path().join("done.json"), &opts, body)
        .expect("staged")
        .persist()
        .expect("persisted");
    // Staged and dropped: removed by its own destructor, no longer pending.
    drop(stage(&dir.path().join("dropped.json"), &opts, body).expect("staged"));
    let a = stage(&dir.path().join("a.json"), &opts, body).expect("staged");
    let b = stage(&dir.path().join("b.json"), &opts, body).expect("staged");
    assert_eq!(temporaries(dir.path()).len(), 2);

    assert_eq!(remove_staged_temporaries(), 2);
    assert_eq!(temporaries(dir.path()), Vec::<String>::new());
    assert_eq!(
        std::fs::read(dir.path().join("done.json")).expect("kept"),
        b"{}\n"
    );
    // A persist after the handler ran fails cleanly, and writes nothing.
    assert!(matches!(a.persist(), Err(WriteError::Io { .. })));
    drop(b);
    assert!(!dir.path().join("a.json").exists());
    assert_eq!(remove_staged_temporaries(), 0, "nothing pending any more");
}
