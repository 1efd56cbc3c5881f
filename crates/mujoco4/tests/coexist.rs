//! MuJoCo 2.2 (crates/mujoco22, linked) and the pinned MuJoCo (this crate, opened at run
//! time) in one process: each engine calls its own library, its own globals included.

use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
use modevo_mujoco22 as mj22;
use modevo_mujoco4 as mj4;
use std::ffi::{c_char, CStr};
use std::sync::Arc;

const ROBOT: &str = include_str!("robot.xml");

/// glibc's RTLD_NOLOAD: return the handle of a library already loaded, load nothing.
const RTLD_NOLOAD: i32 = 0x0004;

fn both() -> (Arc<mj22::Model>, Arc<mj4::Model>) {
    (
        Arc::new(mj22::Model::from_xml_str(ROBOT, "robot.xml").unwrap()),
        Arc::new(mj4::Model::from_xml_str(ROBOT, "robot.xml").unwrap()),
    )
}

#[test]
fn each_engine_reports_its_own_version() {
    mj22::init().unwrap();
    mj4::init().unwrap();
    assert_eq!(mj22::version_string(), "2.2.2");
    assert_eq!(mj22::version(), 222);
    assert_eq!(mj4::version_string().unwrap(), "4.2.0");
    assert_eq!(mj4::version().unwrap(), 4_002_000);
}

#[test]
fn both_compile_and_step_the_same_robot() {
    let (m22, m4) = both();
    assert_eq!(
        (m22.nq(), m22.nv(), m22.nu(), m22.nsensordata()),
        (m4.nq(), m4.nv(), m4.nu(), m4.nsensordata())
    );
    for name in ["m1_jpos", "m0_quat", "m0_vel", "m1_touch"] {
        assert_eq!(
            m22.sensor(name).unwrap(),
            m4.sensor(name).unwrap(),
            "{name}"
        );
    }
    let (mut d22, mut d4) = (mj22::Data::new(m22).unwrap(), mj4::Data::new(m4).unwrap());
    // Free fall (the box starts 26 cm above the floor): no contact, so both engines
    // integrate the same Euler steps; their states agree to rounding.
    for _ in 0..50 {
        d22.step().unwrap();
        d4.step().unwrap();
    }
    assert_eq!((d22.contact_count(), d4.contact_count()), (0, 0));
    for (a, b) in d22.qpos().iter().zip(d4.qpos()) {
        assert!((a - b).abs() < 1e-12, "2.2 {a} vs 4.x {b}");
    }
    let z = 0.3 - 0.5 * 9.81 * (0.1f64 * 0.1);
    assert!((d4.qpos()[2] - z).abs() < 1e-3, "{} vs {z}", d4.qpos()[2]);
    // Then both land and are driven, side by side.
    for s in 50..1000 {
        let u = 1.5 * (s as f64 * 0.01).sin();
        d22.ctrl_mut()[0] = u;
        d4.ctrl_mut()[0] = u;
        d22.step().unwrap();
        d4.step().unwrap();
    }
    for d in [d22.body_position(1), d4.body_position(1)] {
        assert!((0.035..0.06).contains(&d[2]), "on the floor: {d:?}");
    }
    assert!(!d22.instability().any() && !d4.instability().any());
}

/// mju_user_error of each library is its own: an error in either engine comes back as that
/// engine's `Err` (were 4.x's code to read 2.2's global, its error would unwind with
/// crates/mujoco22's payload, which this crate does not catch, and the test would panic).
#[test]
fn errors_reach_the_engine_that_raised_them() {
    let (m22, m4) = both();
    let mut small22 = mj22::Model::clone(&m22);
    small22.set_nstack(10);
    let mut small4 = mj4::Model::clone(&m4);
    small4.set_arena_bytes(1000);
    let mut d22 = mj22::Data::new(Arc::new(small22)).unwrap();
    let mut d4 = mj4::Data::new(Arc::new(small4)).unwrap();
    for _ in 0..3 {
        assert!(matches!(d4.step(), Err(mj4::MujocoError::Runtime(_))));
        assert!(matches!(d22.step(), Err(mj22::MujocoError::Runtime(_))));
    }
    // And on threads of their own, at the same time.
    let t4 = std::thread::spawn(move || (0..200).all(|_| d4.step().is_err()));
    let t22 = std::thread::spawn(move || (0..200).all(|_| d22.step().is_err()));
    assert!(t4.join().unwrap() && t22.join().unwrap());
    assert!(!std::path::Path::new("MUJOCO_LOG.TXT").exists());
}

type Callback = Option<unsafe extern "C" fn(*const c_char)>;

/// The symbols themselves: the process's global scope is 2.2's, and the opened library keeps
/// its own definitions (globals included) out of it.
#[test]
fn the_global_scope_is_2_2s_and_the_4x_library_is_private() {
    mj22::init().unwrap();
    mj4::init().unwrap();
    let global = Library::this();
    // SAFETY: the library is already loaded (RTLD_NOLOAD) and stays loaded for the
    // process's life (modevo-mujoco4 never closes it); the symbols are MuJoCo's
    // `const char* mj_versionString(void)` and `void (*mju_user_error)(const char*)`.
    unsafe {
        let private = Library::open(
            Some(mj4::library_path()),
            RTLD_NOW | RTLD_LOCAL | RTLD_NOLOAD,
        )
        .expect("modevo-mujoco4 has the library open");
        let version = |lib: &Library| {
            let f = lib
                .get::<unsafe extern "C" fn() -> *const c_char>(b"mj_versionString\0")
                .unwrap();
            CStr::from_ptr(f()).to_string_lossy().into_owned()
        };
        assert_eq!(
            version(&global),
            "2.2.2",
            "mj_versionString resolves to 2.2"
        );
        assert_eq!(version(&private), "4.2.0");
        // A 4.x-only function is not in the global scope.
        assert!(global.get::<*const ()>(b"mju_setLogHandler\0").is_err());
        assert!(private.get::<*const ()>(b"mju_setLogHandler\0").is_ok());
        // Two distinct mju_user_error variables, each set by its own crate.
        let e22 = *global.get::<*mut Callback>(b"mju_user_error\0").unwrap();
        let e4 = *private.get::<*mut Callback>(b"mju_user_error\0").unwrap();
        assert_ne!(e22, e4);
        let (h22, h4) = (*e22, *e4);
        assert!(h22.is_some() && h4.is_some());
        assert_ne!(
            h22.map(|f| f as usize),
            h4.map(|f| f as usize),
            "each library calls its own crate's handler"
        );
    }
}

/// The control of step `s` in [`matches_the_wheel_run_by_python`]: exact numbers, so that
/// Python and Rust feed the same bits.
fn square(s: usize) -> f64 {
    [-1.5, 0.0, 1.5][(s / 100) % 3]
}

/// The library opened here, beside 2.2, computes what the wheel computes in a process of its
/// own: the same trajectory, bit for bit, as Python's `mujoco` (skipped, with a note, where
/// python3 cannot import it).
#[test]
fn matches_the_wheel_run_by_python() {
    let script = r#"
import sys, mujoco
m = mujoco.MjModel.from_xml_string(open(sys.argv[1]).read())
d = mujoco.MjData(m)
for s in range(1000):
    d.ctrl[0] = [-1.5, 0.0, 1.5][(s // 100) % 3]
    mujoco.mj_step(m, d)
print(mujoco.__version__)
print(" ".join(float(x).hex() for x in list(d.qpos) + list(d.qvel) + list(d.sensordata)))
"#;
    let xml = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/robot.xml");
    let out = match std::process::Command::new("python3")
        .args(["-c", script, xml])
        .output()
    {
        Ok(o) if o.status.success() => String::from_utf8(o.stdout).unwrap(),
        _ => {
            eprintln!("skipped: python3 cannot import mujoco");
            return;
        }
    };
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some(mj4::PINNED_VERSION), "python's mujoco");
    let python: Vec<&str> = lines.next().unwrap().split(' ').collect();

    mj22::init().unwrap();
    let (_, m4) = both();
    let mut d = mj4::Data::new(m4).unwrap();
    for s in 0..1000 {
        d.ctrl_mut()[0] = square(s);
        d.step().unwrap();
    }
    let rust: Vec<String> = d
        .qpos()
        .iter()
        .chain(d.qvel())
        .chain(d.sensordata())
        .map(|x| hex(*x))
        .collect();
    assert_eq!(rust, python);
}

/// `x` as Python's `float.hex()` writes it (e.g. `-0x1.8000000000000p+0`, `0x0.0p+0`).
fn hex(x: f64) -> String {
    if x == 0.0 {
        return if x.is_sign_negative() {
            "-0x0.0p+0"
        } else {
            "0x0.0p+0"
        }
        .into();
    }
    assert!(x.is_finite(), "{x}");
    let bits = x.to_bits();
    let sign = if bits >> 63 == 1 { "-" } else { "" };
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let mant = bits & ((1 << 52) - 1);
    let (lead, e) = if exp == 0 {
        (0, -1022)
    } else {
        (1, exp - 1023)
    };
    format!("{sign}0x{lead}.{mant:013x}p{e:+}")
}
