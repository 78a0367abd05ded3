//! Unpacking refuses every broken or hostile FMU with a clear error, before loading
//! anything, and keeps what it unpacks private and temporary. The bad FMUs are made here,
//! from scratch or from a copy of a reference FMU.

mod common;

use std::path::Path;

use common::{fmu_path, fmu_with_description, modified_fmu, write_zip};
use fmi::{Fmu, FmuError, UnpackOptions};

/// Unpacks into a folder of the test's own, to see what is left behind.
fn unpack_into(parent: &Path, fmu: &Path) -> Result<Fmu, FmuError> {
    Fmu::unpack_with(
        fmu,
        &UnpackOptions {
            parent_directory: Some(parent.to_path_buf()),
            ..UnpackOptions::default()
        },
    )
}

fn is_empty(folder: &Path) -> bool {
    std::fs::read_dir(folder).expect("folder").next().is_none()
}

#[test]
fn the_unpack_folder_is_private_and_removed_with_the_last_user() {
    use std::os::unix::fs::PermissionsExt;
    let parent = tempfile::tempdir().expect("temp");
    let fmu = unpack_into(parent.path(), &fmu_path("fmi2", "BouncingBall")).expect("unpack");
    let folder = fmu.directory().to_path_buf();
    assert!(folder.starts_with(parent.path()));
    let mode = std::fs::metadata(&folder)
        .expect("folder")
        .permissions()
        .mode();
    assert_eq!(mode & 0o777, 0o700);
    assert!(fmu
        .binary_path()
        .ends_with("binaries/linux64/BouncingBall.so"));
    assert!(folder.join("modelDescription.xml").is_file());

    let instance = fmu.instantiate("ball", |_| {}).expect("instantiate");
    drop(fmu);
    assert!(folder.is_dir(), "the instance still uses it");
    drop(instance);
    assert!(!folder.exists());
    assert!(is_empty(parent.path()));
}

#[test]
fn a_corrupt_zip_is_refused() {
    let folder = tempfile::tempdir().expect("temp");
    let garbage = folder.path().join("garbage.fmu");
    std::fs::write(&garbage, b"this is not a zip archive at all").expect("write");
    match Fmu::unpack(&garbage) {
        Err(error @ FmuError::Zip { .. }) => {
            assert!(error
                .to_string()
                .starts_with(&format!("{}: not a valid FMU archive", garbage.display())))
        }
        other => panic!("{other:?}"),
    }

    // A real FMU cut in half has lost its central directory.
    let bytes = std::fs::read(fmu_path("fmi3", "Dahlquist")).expect("fixture");
    let truncated = folder.path().join("truncated.fmu");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).expect("write");
    assert!(matches!(Fmu::unpack(&truncated), Err(FmuError::Zip { .. })));

    // Damage inside an entry: its data no longer matches its checksum.
    let mut damaged_bytes = bytes.clone();
    let middle = damaged_bytes.len() / 3;
    for byte in &mut damaged_bytes[middle..middle + 64] {
        *byte ^= 0x5a;
    }
    let damaged = folder.path().join("damaged.fmu");
    std::fs::write(&damaged, &damaged_bytes).expect("write");
    assert!(matches!(Fmu::unpack(&damaged), Err(FmuError::Zip { .. })));

    let missing = folder.path().join("missing.fmu");
    assert!(matches!(
        Fmu::unpack(&missing),
        Err(FmuError::Io {
            action: "open the FMU",
            ..
        })
    ));
}

#[test]
fn a_zip_without_model_description_is_refused() {
    let folder = tempfile::tempdir().expect("temp");
    let fmu = folder.path().join("empty.fmu");
    write_zip(
        &fmu,
        &[
            ("resources/readme.txt", b"hello"),
            ("sub/modelDescription.xml", b"<fmiModelDescription/>"),
        ],
    );
    let error = unpack_into(folder.path(), &fmu).expect_err("no description");
    assert!(matches!(error, FmuError::MissingModelDescription { .. }));
    assert_eq!(
        error.to_string(),
        format!(
            "{}: no modelDescription.xml at the root of the archive",
            fmu.display()
        )
    );
}

#[test]
fn zip_slip_entries_are_refused_before_anything_is_written() {
    let parent = tempfile::tempdir().expect("temp");
    let archives = tempfile::tempdir().expect("temp");
    for (index, evil) in ["../evil.txt", "resources/../../evil.txt", "/tmp/evil.txt"]
        .iter()
        .enumerate()
    {
        let fmu = archives.path().join(format!("slip{index}.fmu"));
        modified_fmu("fmi2", "Dahlquist", &fmu, |entries| {
            entries.push((evil.to_string(), b"owned".to_vec()));
        });
        match unpack_into(parent.path(), &fmu) {
            Err(FmuError::UnsafeEntry { entry, reason, .. }) => {
                assert_eq!(entry, *evil);
                assert!(reason.contains("not allowed"), "{reason}");
            }
            other => panic!("{evil}: {other:?}"),
        }
        assert!(is_empty(parent.path()), "nothing unpacked for {evil}");
    }
    assert!(!archives.path().join("evil.txt").exists());
}

#[test]
fn a_missing_platform_binary_names_the_expected_path_and_the_platforms_there_are() {
    let folder = tempfile::tempdir().expect("temp");
    let parent = tempfile::tempdir().expect("temp");
    for (version, expected) in [
        ("fmi2", "binaries/linux64/BouncingBall.so"),
        ("fmi3", "binaries/x86_64-linux/BouncingBall.so"),
    ] {
        let fmu = folder.path().join(format!("{version}-windows-only.fmu"));
        modified_fmu(version, "BouncingBall", &fmu, |entries| {
            entries.retain(|(name, _)| !name.starts_with("binaries/"));
            entries.push(("binaries/win64/BouncingBall.dll".to_string(), Vec::new()));
            entries.push((
                "binaries/darwin64/BouncingBall.dylib".to_string(),
                Vec::new(),
            ));
        });
        match unpack_into(parent.path(), &fmu) {
            Err(error @ FmuError::MissingBinary { .. }) => assert_eq!(
                error.to_string(),
                format!(
                    "{}: no binary for this platform: expected {expected}; \
                     the FMU has binaries for: darwin64, win64",
                    fmu.display()
                )
            ),
            other => panic!("{version}: {other:?}"),
        }
        assert!(is_empty(parent.path()), "refused before unpacking");
    }
}

#[test]
fn a_model_exchange_only_fmu_unpacks_and_is_refused_as_co_simulation() {
    let parent = tempfile::tempdir().expect("temp");
    let archives = tempfile::tempdir().expect("temp");
    let fmu = archives.path().join("me.fmu");
    fmu_with_description("fmi2", "BouncingBall", &fmu, |xml| {
        let start = xml.find("<CoSimulation").expect("CS");
        let end = xml.find("</CoSimulation>").expect("CS end") + "</CoSimulation>".len();
        format!("{}{}", &xml[..start], &xml[end..])
    });
    let unpacked = unpack_into(parent.path(), &fmu).expect("Model Exchange only");
    match unpacked.instantiate("cs", |_| {}) {
        Err(FmuError::NotCoSimulation { file, interfaces }) => {
            assert_eq!(file, fmu.join("modelDescription.xml"));
            assert_eq!(interfaces, "Model Exchange");
        }
        Err(other) => panic!("{other:?}"),
        Ok(_) => panic!("a Co-Simulation instance of a Model Exchange FMU"),
    }
    unpacked
        .instantiate_model_exchange("me", |_| {})
        .expect("a Model Exchange instance");
}

#[test]
fn an_fmu_with_neither_interface_is_refused_before_it_is_unpacked() {
    let parent = tempfile::tempdir().expect("temp");
    let archives = tempfile::tempdir().expect("temp");
    let fmu = archives.path().join("se.fmu");
    fmu_with_description("fmi3", "Dahlquist", &fmu, |xml| {
        xml.replace("<CoSimulation", "<ScheduledExecution")
            .replace("<ModelExchange", "<ScheduledExecution")
    });
    match unpack_into(parent.path(), &fmu) {
        Err(FmuError::NoSupportedInterface { file, interfaces }) => {
            assert_eq!(file, fmu.join("modelDescription.xml"));
            assert_eq!(interfaces, "Scheduled Execution");
        }
        other => panic!("{other:?}"),
    }
    assert!(is_empty(parent.path()));
}

#[test]
fn an_unknown_fmi_version_is_refused() {
    let folder = tempfile::tempdir().expect("temp");
    let fmu = folder.path().join("fmi1.fmu");
    fmu_with_description("fmi3", "Dahlquist", &fmu, |xml| {
        xml.replace(r#"fmiVersion="3.0""#, r#"fmiVersion="1.0""#)
    });
    let error = Fmu::unpack(&fmu).expect_err("FMI 1");
    assert!(matches!(&error, FmuError::UnsupportedFmiVersion { version, .. } if version == "1.0"));
    assert_eq!(
        error.to_string(),
        format!(
            "{}: fmiVersion \"1.0\" is not supported (only 2.0 and 3.0)",
            fmu.join("modelDescription.xml").display()
        )
    );
}

#[test]
fn malformed_xml_is_refused_with_line_and_column() {
    let folder = tempfile::tempdir().expect("temp");
    let fmu = folder.path().join("broken.fmu");
    let mut expected = (0, 0);
    fmu_with_description("fmi2", "Dahlquist", &fmu, |xml| {
        let broken = xml.replacen("<ModelVariables>", "<ModelVariables> & ", 1);
        let offset = broken.find(" & ").expect("inserted") + 1;
        let before = &broken[..offset];
        let line = before.matches('\n').count() + 1;
        let column = offset - before.rfind('\n').map_or(0, |newline| newline + 1) + 1;
        expected = (line as u32, column as u32);
        broken
    });
    let error = Fmu::unpack(&fmu).expect_err("malformed");
    let text = error.to_string();
    match error {
        FmuError::Xml {
            file, line, column, ..
        } => {
            assert_eq!(file, fmu.join("modelDescription.xml"));
            assert_eq!((line, column), expected, "{text}");
            assert!(text.starts_with(&format!("{}:{line}:{column}: ", file.display())));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn entry_count_and_size_are_bounded() {
    let fmu = fmu_path("fmi3", "BouncingBall");
    let few_entries = UnpackOptions {
        max_entries: 5,
        ..UnpackOptions::default()
    };
    match Fmu::unpack_with(&fmu, &few_entries) {
        Err(error @ FmuError::TooManyEntries { .. }) => {
            assert!(
                error.to_string().ends_with("more than the limit of 5"),
                "{error}"
            )
        }
        other => panic!("{other:?}"),
    }
    let few_bytes = UnpackOptions {
        max_total_size: 10_000,
        ..UnpackOptions::default()
    };
    match Fmu::unpack_with(&fmu, &few_bytes) {
        Err(error @ FmuError::TooLarge { limit: 10_000, .. }) => assert!(
            error
                .to_string()
                .ends_with("unpacks to more than the limit of 10000 bytes"),
            "{error}"
        ),
        other => panic!("{other:?}"),
    }
}
