//! What every layer of modevo shares: numbers written for MJCF and messages ([`num`]),
//! files a user names read within limits ([`files`]), bounds several layers check
//! ([`limits`]), the limits on MJCF input both MuJoCo versions check before they compile
//! a user's model ([`screen`]), and errors as one paragraph ([`errors`]). It depends on nothing of modevo.

pub mod errors;
pub mod files;
pub mod limits;
pub mod num;
pub mod physical;
pub mod screen;

pub use errors::{error_message, ECHO_LIMIT};
pub use files::{read_user_file, read_user_text};
pub use num::num;
