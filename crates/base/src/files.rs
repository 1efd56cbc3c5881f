//! Files a user names, read within limits: refused before reading when they are not
//! regular files or are larger than the limit for their kind.

use std::path::Path;

/// Reads a file a user named whose size modevo does not control (a config, a genome, a
/// height map, an MJCF model), refusing before reading anything what is not a regular file
/// — a folder, a device such as `/dev/zero` (which never ends), a FIFO or a socket (which
/// block) — and a file of more than `limit` bytes; `what` names the kind of file in that
/// message ("a config file"). The file is read through [`std::io::Read::take`], so one that
/// grows while it is read stops at the limit too. The error is the reason, for the caller
/// to put after the file's name: "is a character device, not a regular file".
pub fn read_user_file(path: &Path, limit: u64, what: &str) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let refuse = |why: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, why);
    let too_large = |len: u64| {
        refuse(format!(
            "holds {len} bytes, more than modevo's limit of {limit} bytes ({}) for {what}",
            human_bytes(limit)
        ))
    };
    let kind = |m: &std::fs::Metadata| -> Option<&'static str> {
        let t = m.file_type();
        if t.is_file() {
            return None;
        }
        if t.is_dir() {
            return Some("a folder");
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if t.is_char_device() {
                return Some("a character device");
            }
            if t.is_block_device() {
                return Some("a block device");
            }
            if t.is_fifo() {
                return Some("a FIFO");
            }
            if t.is_socket() {
                return Some("a socket");
            }
        }
        Some("not a regular file")
    };
    let not_a_file = |k: &str| refuse(format!("is {k}, not a regular file"));
    // Before opening: opening a FIFO for reading blocks until a writer comes.
    let meta = std::fs::metadata(path)?;
    if let Some(k) = kind(&meta) {
        return Err(not_a_file(k));
    }
    if meta.len() > limit {
        return Err(too_large(meta.len()));
    }
    let file = std::fs::File::open(path)?;
    // The file opened may not be the one looked at (replaced in between).
    if let Some(k) = kind(&file.metadata()?) {
        return Err(not_a_file(k));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

/// [`read_user_file`] for a text file: UTF-8 or refused.
pub fn read_user_text(path: &Path, limit: u64, what: &str) -> std::io::Result<String> {
    String::from_utf8(read_user_file(path, limit, what)?).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("is not UTF-8 text, which {what} must be"),
        )
    })
}

/// 16 MiB, 64 KiB, 100 bytes.
fn human_bytes(n: u64) -> String {
    match n {
        n if n >= 1 << 30 && n % (1 << 30) == 0 => format!("{} GiB", n >> 30),
        n if n >= 1 << 20 && n % (1 << 20) == 0 => format!("{} MiB", n >> 20),
        n if n >= 1 << 10 && n % (1 << 10) == 0 => format!("{} KiB", n >> 10),
        n => format!("{n} bytes"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn user_files_are_read_only_when_regular_and_bounded() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.toml");
        std::fs::write(&f, "x = 1\n").unwrap();
        assert_eq!(read_user_text(&f, 6, "a config file").unwrap(), "x = 1\n");
        let e = read_user_file(&f, 5, "a config file")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "holds 6 bytes, more than modevo's limit of 5 bytes (5 bytes) for a config file"
        );
        let e = read_user_file(dir.path(), 100, "a config file").unwrap_err();
        assert_eq!(e.to_string(), "is a folder, not a regular file");
        let e = read_user_file(Path::new("/dev/zero"), 100, "a config file").unwrap_err();
        assert_eq!(e.to_string(), "is a character device, not a regular file");
        std::fs::write(&f, [0xff, 0xfe]).unwrap();
        let e = read_user_text(&f, 100, "a config file").unwrap_err();
        assert!(e.to_string().contains("not UTF-8"), "{e}");
        assert_eq!(human_bytes(16 << 20), "16 MiB");
    }
}
