//! fmi2Instantiate's `fmuResourceLocation`: a URI (RFC 3986) of the unzipped
//! FMU's `resources` folder, as a path. FMI 2.0 (section 2.1.5) names the
//! `file` scheme; importers write it as `file:///C:/dir`, `file:/dir` or
//! `file://localhost/dir`, with `%XX` escapes.

use std::path::PathBuf;

/// The folder a resource URI names, or None when it is not a `file` URI.
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    // Schemes are case-insensitive (RFC 3986 section 3.1): `File:` too.
    let rest = uri
        .get(..5)
        .filter(|scheme| scheme.eq_ignore_ascii_case("file:"))
        .map(|_| &uri[5..])?;
    // file://host/path: only the local host is a folder here.
    let path = match rest.strip_prefix("//") {
        Some(after) => {
            let slash = after.find('/').unwrap_or(after.len());
            let host = &after[..slash];
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return None;
            }
            &after[slash..]
        }
        None => rest,
    };
    let decoded = percent_decode(path)?;
    // /C:/dir → C:/dir (a Windows drive letter).
    let bytes = decoded.as_bytes();
    let path = if bytes.len() >= 3
        && bytes[0] == b'/'
        && bytes[2] == b':'
        && bytes[1].is_ascii_alphabetic()
    {
        decoded[1..].to_owned()
    } else {
        decoded
    };
    (!path.is_empty()).then(|| PathBuf::from(path))
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_forms_importers_write() {
        let p = |s: &str| resource_path(s).map(|p| p.to_string_lossy().into_owned());
        assert_eq!(
            p("file:///tmp/fmu/resources").as_deref(),
            Some("/tmp/fmu/resources")
        );
        assert_eq!(
            p("file:/tmp/fmu/resources/").as_deref(),
            Some("/tmp/fmu/resources/")
        );
        assert_eq!(p("file://localhost/tmp/a%20b").as_deref(), Some("/tmp/a b"));
        assert_eq!(
            p("file:///C:/Users/x/resources").as_deref(),
            Some("C:/Users/x/resources")
        );
        for scheme in ["File", "FILE", "fiLE"] {
            assert_eq!(
                p(&format!("{scheme}:///tmp/fmu/resources")).as_deref(),
                Some("/tmp/fmu/resources")
            );
        }
        assert_eq!(p("fil"), None);
        assert_eq!(p("filé:///x"), None);
        assert_eq!(p("file://server/share"), None);
        assert_eq!(p("http://example/x"), None);
        assert_eq!(p("file:///bad%zz"), None);
    }
}
