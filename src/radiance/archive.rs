//! Packing an export: a POSIX ustar archive in memory (for `POST /v1/export/radiance`) and
//! writing the files into a directory (for `roadlux export-radiance SCHEME.json DIR`).
//! No dependencies; paths are checked so that an archive or directory never escapes its root.

use std::io;
use std::path::{Component, Path};

/// Whether `p` is a safe relative path: non-empty, no root, no `..`, no `.`-only parts, ASCII.
pub fn is_safe_relative(p: &str) -> bool {
    !p.is_empty()
        && p.is_ascii()
        && !p.contains('\\')
        && Path::new(p)
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
}

fn octal(field: &mut [u8], v: u64) {
    // width − 1 octal digits, NUL-terminated
    let s = format!("{:0w$o}", v, w = field.len() - 1);
    field[..s.len()].copy_from_slice(s.as_bytes());
    field[s.len()] = 0;
}

/// The files as an uncompressed POSIX ustar archive under the directory `root` (mode 0644,
/// `run.sh` 0755, mtime 0 so the bytes depend on the contents only). Paths longer than the
/// 100-byte ustar name field are split into prefix/name; a path that cannot be represented or is
/// not a safe relative path is an error naming it.
pub fn tar(root: &str, files: &[(String, Vec<u8>)]) -> Result<Vec<u8>, String> {
    if !is_safe_relative(root) {
        return Err(format!(
            "archive root \"{root}\" is not a safe relative path"
        ));
    }
    let mut out = Vec::new();
    for (path, data) in files {
        if !is_safe_relative(path) {
            return Err(format!("file \"{path}\" is not a safe relative path"));
        }
        let full = format!("{root}/{path}");
        let (prefix, name) = if full.len() <= 100 {
            ("", full.as_str())
        } else {
            match full[..full.len().min(156)].rfind('/') {
                Some(i) if full.len() - i - 1 <= 100 && i <= 155 => (&full[..i], &full[i + 1..]),
                _ => return Err(format!("path \"{full}\" is too long for a ustar archive")),
            }
        };
        let mut h = [0u8; 512];
        h[..name.len()].copy_from_slice(name.as_bytes());
        let mode = if path.ends_with(".sh") { 0o755 } else { 0o644 };
        octal(&mut h[100..108], mode);
        octal(&mut h[108..116], 0);
        octal(&mut h[116..124], 0);
        octal(&mut h[124..136], data.len() as u64);
        octal(&mut h[136..148], 0);
        h[156] = b'0';
        h[257..263].copy_from_slice(b"ustar\0");
        h[263..265].copy_from_slice(b"00");
        h[345..345 + prefix.len()].copy_from_slice(prefix.as_bytes());
        // checksum: sum of the header bytes with the checksum field taken as spaces
        h[148..156].copy_from_slice(b"        ");
        let sum: u64 = h.iter().map(|&b| b as u64).sum();
        let s = format!("{:06o}\0 ", sum);
        h[148..156].copy_from_slice(s.as_bytes());
        out.extend_from_slice(&h);
        out.extend_from_slice(data);
        let pad = (512 - data.len() % 512) % 512;
        out.extend(std::iter::repeat_n(0u8, pad));
    }
    out.extend(std::iter::repeat_n(0u8, 1024));
    Ok(out)
}

/// Write the files below `dir` (created if needed); `run.sh` is made executable on Unix.
pub fn write_files(dir: &Path, files: &[(String, Vec<u8>)]) -> io::Result<()> {
    for (path, data) in files {
        if !is_safe_relative(path) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("file \"{path}\" is not a safe relative path"),
            ));
        }
        let f = dir.join(path);
        if let Some(parent) = f.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(&f, data)?;
        #[cfg(unix)]
        if path.ends_with(".sh") {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o755))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsafe_paths_are_refused() {
        for p in ["", "/etc/passwd", "../x", "a/../../b", "./a", "a\\b", "é"] {
            assert!(!is_safe_relative(p), "{p}");
        }
        assert!(is_safe_relative("surfaces/0_R3.dat"));
        assert!(tar("scene", &[("../x".into(), vec![])]).is_err());
    }

    #[test]
    fn tar_headers_are_valid_ustar() {
        let files = vec![
            ("run.sh".to_string(), b"#!/bin/sh\n".to_vec()),
            ("a/b.txt".to_string(), vec![b'x'; 600]),
        ];
        let t = tar("scene", &files).unwrap();
        // 2 headers + data padded to 512 (1 + 2 blocks) + 2 end blocks
        assert_eq!(t.len(), 512 * (1 + 1 + 1 + 2 + 2));
        let h = &t[..512];
        assert_eq!(&h[..12], b"scene/run.sh");
        assert_eq!(&h[257..263], b"ustar\0");
        assert_eq!(&h[100..107], b"0000755");
        let stored: u64 =
            u64::from_str_radix(std::str::from_utf8(&h[148..154]).unwrap(), 8).unwrap();
        let mut hh = h.to_vec();
        hh[148..156].copy_from_slice(b"        ");
        assert_eq!(stored, hh.iter().map(|&b| b as u64).sum::<u64>());
        let size = u64::from_str_radix(std::str::from_utf8(&t[1024 + 124..1024 + 135]).unwrap(), 8)
            .unwrap();
        assert_eq!(size, 600);
    }
}
