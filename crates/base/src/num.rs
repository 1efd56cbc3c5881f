//! Numbers as modevo writes them into MJCF and messages.

/// Formats a number in its shortest form that reads back to the same `f64` (Rust's
/// shortest round-trip digits; plain decimals, scientific notation only for magnitudes
/// below 1e-5 or from 1e16 on), so MuJoCo compiles exactly the values modevo computed and
/// an external driver reading `robot.xml` sees them bit for bit (docs/export.md). `-0`
/// is written `0`.
pub fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if a.is_finite() && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}
