//! A library missing at run time is an `Err` that names the path, never a panic (its own
//! test binary: the library is opened once per process).

use modevo_mujoco4::{self as mujoco, Model, MujocoError};

#[test]
fn a_missing_library_is_an_err_naming_the_path() {
    let path = "/nonexistent/libmujoco.so.4.2.0";
    // The only test of this process, so nothing reads the environment meanwhile.
    std::env::set_var(mujoco::LIBRARY_ENV, path);
    assert_eq!(mujoco::library_path().to_str(), Some(path));
    let err = mujoco::init().unwrap_err();
    assert!(matches!(&err, MujocoError::Library { path: p, .. } if p.to_str() == Some(path)));
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(msg.contains(path), "{msg}");
    assert!(
        msg.contains(&format!("pip install mujoco=={}", mujoco::PINNED_VERSION)),
        "{msg}"
    );
    assert!(!msg.contains('\n'), "{msg}");
    // Every entry point says the same, every time.
    assert!(mujoco::version_string().is_err());
    assert!(mujoco::version().is_err());
    let err = Model::from_xml_str("<mujoco/>", "empty").unwrap_err();
    assert!(err.to_string().contains(path), "{err}");
    assert!(matches!(
        Model::from_xml_str("<mujoco/>", "empty"),
        Err(MujocoError::Library { .. })
    ));
}
