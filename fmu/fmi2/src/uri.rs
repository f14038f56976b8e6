//! The resource location of fmi2Instantiate: a URI of the unpacked `resources/` folder.

use std::path::PathBuf;

/// The local folder named by a `file:` URI.
///
/// Accepted: `file:///abs/path`, `file:/abs/path` (what several importers send) and
/// `file://localhost/abs/path`, percent-decoded (`%20` is a space). A Windows drive path
/// (`file:///C:/dir`) keeps its drive letter. Anything else (another scheme, another host, a
/// relative path, a bad `%` escape) is an `Err` naming what is wrong.
pub fn resource_dir(location: &str) -> Result<PathBuf, String> {
    let Some(rest) = strip_prefix_ignore_case(location, "file:") else {
        return Err(format!("resource location `{location}` is not a file: URI"));
    };
    let path = if let Some(after_authority) = rest.strip_prefix("//") {
        // `file://host/path`: only an empty host or localhost name this machine.
        let (host, path) = match after_authority.find('/') {
            Some(slash) => after_authority.split_at(slash),
            None => (after_authority, ""),
        };
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!(
                "resource location `{location}` names the host `{host}`; only local files are supported"
            ));
        }
        path
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!(
            "resource location `{location}` is not an absolute path"
        ));
    }
    let decoded = percent_decode(path)
        .ok_or_else(|| format!("resource location `{location}` has an invalid % escape"))?;
    let decoded = String::from_utf8(decoded)
        .map_err(|_| format!("resource location `{location}` is not UTF-8 once decoded"))?;
    Ok(PathBuf::from(strip_drive_slash(&decoded)))
}

fn strip_prefix_ignore_case<'a>(text: &'a str, prefix: &str) -> Option<&'a str> {
    let head = text.get(..prefix.len())?;
    head.eq_ignore_ascii_case(prefix)
        .then(|| &text[prefix.len()..])
}

/// `/C:/dir` → `C:/dir`; other paths unchanged.
fn strip_drive_slash(path: &str) -> &str {
    let bytes = path.as_bytes();
    if bytes.len() >= 3 && bytes[0] == b'/' && bytes[1].is_ascii_alphabetic() && bytes[2] == b':' {
        &path[1..]
    } else {
        path
    }
}

fn percent_decode(text: &str) -> Option<Vec<u8>> {
    let bytes = text.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let high = hex_value(*bytes.get(i + 1)?)?;
            let low = hex_value(*bytes.get(i + 2)?)?;
            decoded.push(high << 4 | low);
            i += 3;
        } else {
            decoded.push(bytes[i]);
            i += 1;
        }
    }
    Some(decoded)
}

fn hex_value(digit: u8) -> Option<u8> {
    match digit {
        b'0'..=b'9' => Some(digit - b'0'),
        b'a'..=b'f' => Some(digit - b'a' + 10),
        b'A'..=b'F' => Some(digit - b'A' + 10),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_local_forms_give_the_same_path() {
        for uri in [
            "file:///data/fmu/resources",
            "file:/data/fmu/resources",
            "file://localhost/data/fmu/resources",
            "FILE:///data/fmu/resources",
        ] {
            assert_eq!(
                resource_dir(uri),
                Ok(PathBuf::from("/data/fmu/resources")),
                "{uri}"
            );
        }
    }

    #[test]
    fn percent_escapes_are_decoded() {
        assert_eq!(
            resource_dir("file:///data/my%20fmu/r%C3%A9sources/"),
            Ok(PathBuf::from("/data/my fmu/résources/"))
        );
        // A literal `%` is written `%25`.
        assert_eq!(resource_dir("file:/a%25b"), Ok(PathBuf::from("/a%b")));
    }

    #[test]
    fn windows_drive_keeps_its_letter() {
        assert_eq!(
            resource_dir("file:///C:/fmu/resources"),
            Ok(PathBuf::from("C:/fmu/resources"))
        );
    }

    #[test]
    fn other_forms_are_refused_with_a_reason() {
        let cases = [
            ("http://example.com/resources", "not a file: URI"),
            ("/data/resources", "not a file: URI"),
            ("", "not a file: URI"),
            ("file://server/share", "host `server`"),
            ("file:relative/dir", "not an absolute path"),
            ("file:///data/bad%2", "invalid % escape"),
            ("file:///data/bad%zz", "invalid % escape"),
            ("file:///data/%ff", "not UTF-8"),
        ];
        for (uri, reason) in cases {
            let error = resource_dir(uri).expect_err(uri);
            assert!(error.contains(reason), "{uri}: {error}");
        }
    }
}
