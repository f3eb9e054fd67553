use super::test_support::files as listing;
use super::*;

const NAMES: [&str; 3] = ["a.npy", "b.csv", "c.json"];

/// Write set `tag` (each file says its name and the tag) into `dir`.
fn stage_set(dir: &Path, tag: &str) -> Result<Staging> {
    let mut staging = Staging::new(dir)?;
    for n in NAMES {
        let text = format!("{n} of set {tag}\n");
        staging.write_with(n, |w| w.write_all(text.as_bytes()))?;
    }
    Ok(staging)
}

fn write_set(dir: &Path, tag: &str) -> Result<()> {
    stage_set(dir, tag)?.commit()?;
    Ok(())
}

/// Set "old" written into the existing folder `dir` file by file, as a
/// user's own files would be.
fn old_files_by_hand(dir: &Path) -> Result<()> {
    for n in NAMES {
        fs::write(dir.join(n), format!("{n} of set old\n"))?;
    }
    Ok(())
}

/// `dir` anew, holding set "old": in a folder SCAENA made (`made`) or in
/// one of the user's.
fn old_set_in(dir: &Path, made: bool) -> Result<()> {
    let _ = fs::remove_dir_all(dir);
    if made {
        write_set(dir, "old")
    } else {
        fs::create_dir(dir)?;
        old_files_by_hand(dir)
    }
}

/// Which complete set the folder holds ("" for none at all); panics on a
/// mixed or partial one.
fn set_in(dir: &Path) -> String {
    let mut tags = BTreeSet::new();
    let mut missing = 0;
    for n in NAMES {
        match fs::read_to_string(dir.join(n)) {
            Ok(t) => {
                let tag = t
                    .strip_prefix(&format!("{n} of set "))
                    .and_then(|t| t.strip_suffix('\n'))
                    .unwrap_or_else(|| panic!("{n} is partial: {t:?}"));
                tags.insert(tag.to_string());
            }
            Err(_) => missing += 1,
        }
    }
    assert!(
        missing == 0 && tags.len() == 1 || missing == NAMES.len(),
        "mixed set in {}: {tags:?}, {missing} missing ({:?})",
        dir.display(),
        listing(dir)
    );
    tags.into_iter().next().unwrap_or_default()
}

/// The temporary folders left in `root` (one level down too).
fn temporaries(root: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for d in [root.to_path_buf(), root.join("out")] {
        for n in listing(&d) {
            if n.contains("scaena-tmp") {
                found.push(format!("{}/{n}", d.display()));
            }
        }
    }
    found
}

#[test]
fn staged_files_appear_only_on_commit() -> Result<()> {
    let root = tempfile::tempdir()?;
    let dir = root.path().join("out");
    let mut staging = Staging::new(&dir)?;
    staging.write_with("a.csv", |w| w.write_all(b"x,y\n"))?;
    let mut files = Outputs::default();
    files.add("b.json", "{}");
    files.stage(&mut staging)?;
    assert!(!dir.exists(), "nothing in place before the commit");
    let done = staging.commit()?;
    assert_eq!(done.len(), 2);
    assert_eq!(listing(&dir), ["a.csv", "b.json"]);
    assert_eq!(fs::read_to_string(dir.join("a.csv"))?, "x,y\n");
    assert!(dir.join(MARKER).is_file(), "a folder SCAENA made is marked");
    assert!(temporaries(root.path()).is_empty());
    Ok(())
}

#[test]
fn a_commit_replaces_older_files_and_keeps_the_others() -> Result<()> {
    let root = tempfile::tempdir()?;
    // A folder SCAENA made (swapped whole), and one of the user's (in place).
    for made in [true, false] {
        let dir = root.path().join("out");
        old_set_in(&dir, made)?;
        fs::write(dir.join("keep.txt"), "mine")?;
        assert_eq!(set_in(&dir), "old");
        write_set(&dir, "new")?;
        assert_eq!(set_in(&dir), "new");
        assert_eq!(fs::read_to_string(dir.join("keep.txt"))?, "mine");
        assert_eq!(listing(&dir), ["a.npy", "b.csv", "c.json", "keep.txt"]);
        assert_eq!(
            dir.join(MARKER).exists(),
            made,
            "only SCAENA's folder is marked"
        );
        assert!(temporaries(root.path()).is_empty(), "{made}");
    }
    Ok(())
}

#[test]
fn a_staging_dropped_without_commit_leaves_nothing() -> Result<()> {
    let root = tempfile::tempdir()?;
    let dir = root.path().join("deep/er/out");
    {
        let mut staging = Staging::new(&dir)?;
        staging.write_with("a.csv", |w| w.write_all(b"x\n"))?;
        // A writer that fails half-way.
        let failed = staging.write_with("b.csv", |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(failed.is_err());
    }
    assert_eq!(
        listing(root.path()),
        Vec::<String>::new(),
        "not even the parents"
    );
    // In a folder that existed before, only its own files go.
    let dir = root.path().join("out");
    fs::create_dir_all(&dir)?;
    fs::write(dir.join("keep.txt"), "mine")?;
    {
        let mut staging = Staging::new(&dir)?;
        staging.write_with("a.csv", |w| w.write_all(b"x\n"))?;
    }
    assert_eq!(listing(&dir), ["keep.txt"]);
    Ok(())
}

#[test]
fn two_outputs_of_one_name_or_a_bad_name_are_refused() -> Result<()> {
    let root = tempfile::tempdir()?;
    let dir = root.path().join("out");
    let mut staging = Staging::new(&dir)?;
    staging.write_with("a.csv", |w| w.write_all(b"1"))?;
    let e = staging.write_with("a.csv", |w| w.write_all(b"2"));
    assert!(format!("{e:?}").contains("both be named a.csv"), "{e:?}");
    for bad in ["", "..", "x/y", MARKER, &"n".repeat(300)] {
        assert!(staging.write_with(bad, |_| Ok(())).is_err(), "{bad}");
    }
    drop(staging);
    assert!(!dir.exists());
    Ok(())
}

#[cfg(unix)]
#[test]
fn a_planted_link_is_never_followed() -> Result<()> {
    use std::os::unix::fs::symlink;
    let root = tempfile::tempdir()?;
    let victim = root.path().join("victim.txt");
    fs::write(&victim, "precious")?;
    for made in [true, false] {
        let dir = root.path().join("out");
        let _ = fs::remove_dir_all(&dir);
        if made {
            write_set(&dir, "old")?;
        } else {
            fs::create_dir(&dir)?;
        }
        // Every name anyone could guess: the outputs, the marker, the
        // temporary names of earlier versions for the next process ids.
        let pid = std::process::id();
        let mut planted = Vec::new();
        for n in NAMES {
            planted.push(dir.join(n));
            for p in pid..pid + 50 {
                planted.push(dir.join(format!(".{n}.{p}.tmp")));
            }
        }
        if !made {
            planted.push(dir.join(MARKER));
        }
        for p in &planted {
            let _ = fs::remove_file(p);
            symlink(&victim, p)?;
        }
        write_set(&dir, "new")?;
        assert_eq!(fs::read_to_string(&victim)?, "precious", "{made}");
        assert_eq!(set_in(&dir), "new");
        for n in NAMES {
            assert!(!fs::symlink_metadata(dir.join(n))?.file_type().is_symlink());
        }
    }
    Ok(())
}

#[test]
fn a_folder_where_an_output_goes_fails_and_keeps_the_old_set() -> Result<()> {
    let root = tempfile::tempdir()?;
    for made in [true, false] {
        let dir = root.path().join("out");
        old_set_in(&dir, made)?;
        fs::remove_file(dir.join("b.csv"))?;
        fs::create_dir(dir.join("b.csv"))?;
        let e = write_set(&dir, "new").expect_err("a folder is in the way");
        assert!(
            e.to_string().contains("b.csv") && e.to_string().contains("folder"),
            "{e}"
        );
        for n in ["a.npy", "c.json"] {
            assert_eq!(
                fs::read_to_string(dir.join(n))?,
                format!("{n} of set old\n")
            );
        }
        assert!(temporaries(root.path()).is_empty());
    }
    Ok(())
}

/// Every step of every kind of commit, failed and killed: the folder holds
/// the old set or the new set, never a mix; a failure leaves no
/// temporaries, and a kill's are removed by the next run.
#[test]
fn a_failure_or_kill_at_any_step_leaves_a_whole_set() -> Result<()> {
    let root = tempfile::tempdir()?;
    let dir = root.path().join("out");
    // (name, prepare the folder, the steps)
    type Prepare = fn(&Path) -> Result<()>;
    let kinds: [(&str, Prepare); 3] = [
        ("new folder", |_| Ok(())),
        ("SCAENA's folder", |d| write_set(d, "old")),
        ("the user's folder", |d| {
            fs::create_dir(d)?;
            fs::write(d.join("keep.txt"), "mine")?;
            old_files_by_hand(d)
        }),
    ];
    for (kind, prepare) in kinds {
        let in_place = kind == "the user's folder";
        let mut steps = vec![Step::Prepare];
        if in_place {
            steps.extend((0..NAMES.len()).map(Step::Replace));
        } else {
            steps.push(Step::Swap);
        }
        steps.push(Step::Clean);
        let old = if kind == "new folder" { "" } else { "old" };
        for &step in &steps {
            for act in [Act::Fail, Act::Kill] {
                let _ = fs::remove_dir_all(&dir);
                prepare(&dir)?;
                let staging = stage_set(&dir, "new")?;
                let r = staging.commit_with(&|s| if s == step { act } else { Act::Go });
                let what = format!("{kind}, {act:?} at {step:?}");
                // Once the new set is in place, the commit has succeeded.
                assert_eq!(r.is_err(), step != Step::Clean, "{what}: {r:?}");

                match (act, step) {
                    (_, Step::Clean) => assert_eq!(set_in(&dir), "new", "{what}"),
                    (Act::Fail, _) => {
                        assert_eq!(set_in(&dir), old, "{what}");
                        assert!(temporaries(root.path()).is_empty(), "{what}");
                    }
                    // Killed between two renames in place, each file is
                    // whole, old or new (the documented limit of a folder
                    // SCAENA did not make).
                    (Act::Kill, Step::Replace(i)) if i > 0 => {
                        for n in NAMES {
                            let t = fs::read_to_string(dir.join(n))?;
                            assert!(t.ends_with(" of set old\n") || t.ends_with(" of set new\n"));
                        }
                    }
                    (Act::Kill, _) => assert_eq!(set_in(&dir), old, "{what}"),
                    (Act::Go | Act::Unsupported, _) => unreachable!(),
                }
                if in_place {
                    assert_eq!(fs::read_to_string(dir.join("keep.txt"))?, "mine", "{what}");
                }
                if act == Act::Kill {
                    // The next run removes what the killed one left.
                    write_set(&dir, "next")?;
                    assert_eq!(set_in(&dir), "next", "{what}");
                    assert!(
                        temporaries(root.path()).is_empty(),
                        "{what}: {:?}",
                        temporaries(root.path())
                    );
                }
            }
        }
    }
    Ok(())
}

#[test]
fn a_running_staging_is_not_taken_for_a_stale_one() -> Result<()> {
    let root = tempfile::tempdir()?;
    let dir = root.path().join("out");
    let first = stage_set(&dir, "first")?;
    // A second run into the same place meanwhile.
    write_set(&dir, "second")?;
    first.commit()?;
    assert_eq!(set_in(&dir), "first");
    assert!(temporaries(root.path()).is_empty());
    Ok(())
}

#[test]
fn stale_folders_keep_files_scaena_did_not_write() -> Result<()> {
    let root = tempfile::tempdir()?;
    let dir = root.path().join("out");
    write_set(&dir, "old")?;
    // An old folder swapped out by a run killed before it cleared it, in
    // which a file of the user's had landed.
    let stale = root.path().join(".out.scaena-tmp-AAAAAAAAAAAA");
    fs::create_dir(&stale)?;
    fs::write(stale.join(MARKER), "# x\na.npy\n")?;
    fs::write(stale.join("a.npy"), "old")?;
    fs::write(stale.join("user.txt"), "mine")?;
    // Not one of ours at all (the wrong length).
    let other = root.path().join(".out.scaena-tmp-mine");
    fs::create_dir(&other)?;
    fs::write(other.join("x"), "mine")?;
    write_set(&dir, "new")?;
    assert_eq!(listing(&stale), ["user.txt"]);
    assert_eq!(listing(&other), ["x"]);
    Ok(())
}

#[test]
fn an_earlier_versions_folder_is_taken_over_and_its_temporaries_removed() -> Result<()> {
    let root = tempfile::tempdir()?;
    let dir = root.path().join("out");
    fs::create_dir(&dir)?;
    fs::write(dir.join("note-a_results.json"), "{}")?;
    fs::write(dir.join("note-a_wall.png"), "png")?;
    // Left by a killed run of the earlier version (no such process now).
    fs::write(dir.join(".note-a_wall.npy.4000000.tmp"), "partial")?;
    write_set(&dir, "new")?;
    assert!(dir.join(MARKER).is_file(), "now SCAENA's, swapped whole");
    assert_eq!(
        listing(&dir),
        [
            "a.npy",
            "b.csv",
            "c.json",
            "note-a_results.json",
            "note-a_wall.png"
        ]
    );
    // A folder with anything else in it stays the user's.
    let mine = root.path().join("mine");
    fs::create_dir(&mine)?;
    fs::write(mine.join("x_results.json"), "{}")?;
    fs::write(mine.join("notes.txt"), "mine")?;
    // Named like a temporary, but not of an output.
    fs::write(mine.join(".notes.txt.4000000.tmp"), "mine")?;
    write_set(&mine, "new")?;
    assert!(!mine.join(MARKER).exists());
    assert!(mine.join(".notes.txt.4000000.tmp").exists());
    Ok(())
}

#[test]
fn where_folders_cannot_be_exchanged_the_files_go_one_by_one() -> Result<()> {
    let root = tempfile::tempdir()?;
    let dir = root.path().join("out");
    write_set(&dir, "old")?;
    fs::write(dir.join("keep.txt"), "mine")?;
    let staging = stage_set(&dir, "new")?;
    staging.commit_with(&|s| {
        if s == Step::Swap {
            Act::Unsupported
        } else {
            Act::Go
        }
    })?;
    assert_eq!(set_in(&dir), "new");
    assert_eq!(fs::read_to_string(dir.join("keep.txt"))?, "mine");
    assert!(temporaries(root.path()).is_empty());
    Ok(())
}
