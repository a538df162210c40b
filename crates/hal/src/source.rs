//! Where in a configuration file something is: errors that name file, line, column and reason,
//! and a small locator that finds the line and column of a field path (`sensors[2].x`) in RON
//! text.
//!
//! `ron` reports positions for syntax and type errors, but validation happens after parsing
//! (ripgrep's two phases: a struct that mirrors the file, then a validated one), when positions
//! are gone. The locator walks the already-parsed text again to point at the offending field.

use std::fmt;
use std::path::Path;

/// Read a configuration file as text. Bytes that are not UTF-8 are an `InvalidData` error that
/// says where the first one is (byte offset, line and column), not just that there is one.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    String::from_utf8(std::fs::read(path)?).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let good = String::from_utf8_lossy(&e.as_bytes()[..at]);
        let loc = Location::of_offset(&good, at);
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text: byte {at} (line {}, column {}) is not valid UTF-8",
                loc.line, loc.col
            ),
        )
    })
}

/// `text` without a leading UTF-8 byte order mark. Windows editors write one; RON would take it
/// for the first token and report "expected `(`" at 1:1. Positions are then counted from after
/// it, as editors show them.
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// A number for an error message: as written for everyday magnitudes, in exponent form
/// (`1e300`) beyond them, where `{}` would print hundreds of digits.
pub fn num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// A path for a message (an error, a `wrote …` line), so that the user can tell it from the words
/// around it and copy it back into a shell. Never for what goes into output files.
///
/// The rule, one for every message: a path is shown **as it is** when it is plain, and otherwise
/// **quoted and escaped as Rust's `{:?}`** does (`"My Runs/a\nb"`, `"out "`, `"bad\xFFname"`).
/// A path is plain when it is valid UTF-8, not empty, neither starts nor ends with whitespace,
/// holds no whitespace but the ordinary space, and no character that `{:?}` escapes (control
/// characters, and other invisible ones such as U+200B or the bidirectional overrides) other
/// than `"` and `\`. Spaces inside a path are plain: researchers' folders are named like
/// `My Runs/2026-12 (carpet)/`, such a name is readable, and every message about it reads as
/// it did before. In a quoted path every byte that is not UTF-8 is `\xNN`.
///
/// `shown(path)` takes anything that is a path (`Path`, `PathBuf`, `str`, `String`, `OsStr`).
pub fn shown<P: AsRef<Path> + ?Sized>(path: &P) -> Shown<'_> {
    Shown(path.as_ref())
}

/// A path as a message shows it: see [`shown`].
#[derive(Clone, Copy, Debug)]
pub struct Shown<'a>(&'a Path);

impl fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0.to_str() {
            Some(s) if is_plain(s) => f.write_str(s),
            Some(s) => write!(f, "{s:?}"),
            None => quoted_bytes(self.0, f),
        }
    }
}

/// Whether `s` reads the same shown as it is as quoted: see [`shown`].
fn is_plain(s: &str) -> bool {
    let (Some(first), Some(last)) = (s.chars().next(), s.chars().next_back()) else {
        return false;
    };
    if first.is_whitespace() || last.is_whitespace() {
        return false;
    }
    if s.chars().any(|c| c.is_whitespace() && c != ' ') {
        return false;
    }
    // What `{:?}` would escape, asked of the standard library (it knows which characters print),
    // less the three escapes a plain path may hold. `str::escape_debug`, unlike `{:?}`, keeps a
    // combining accent after its letter (a decomposed é, as macOS names files). Every escape is
    // longer than its character, so the lengths tell.
    s.escape_debug().map(char::len_utf8).sum::<usize>()
        == s.len() + s.matches(['"', '\\', '\'']).count()
}

/// A path that is not UTF-8, quoted: its UTF-8 runs escaped as `{:?}` escapes a string, every
/// other byte as `\xNN` (as `{:?}` of a `Path` does, without its `\'` for a quote).
#[cfg(unix)]
fn quoted_bytes(path: &Path, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    use std::os::unix::ffi::OsStrExt;
    f.write_str("\"")?;
    for chunk in path.as_os_str().as_bytes().utf8_chunks() {
        let valid = format!("{:?}", chunk.valid());
        f.write_str(&valid[1..valid.len() - 1])?;
        for b in chunk.invalid() {
            write!(f, "\\x{b:02X}")?;
        }
    }
    f.write_str("\"")
}

/// A path that is not Unicode (Windows: unpaired surrogates), quoted as `{:?}` quotes it.
#[cfg(not(unix))]
fn quoted_bytes(path: &Path, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    write!(f, "{path:?}")
}

/// A line and column in a text file, both 1-based (columns count characters).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Location {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters, not bytes).
    pub col: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

impl Location {
    /// The location of byte offset `offset` in `text` (clamped to the text's end).
    pub fn of_offset(text: &str, offset: usize) -> Self {
        let offset = offset.min(text.len());
        let before = &text[..floor_char_boundary(text, offset)];
        let line = 1 + before.matches('\n').count();
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = 1 + before[line_start..].chars().count();
        Self { line, col }
    }
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// A bad configuration file: which file, where in it (when known) and why.
///
/// Displays as `file:line:col: reason` (or `file: reason` without a location).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SourceError {
    /// The file as the user named it, as [`shown`] shows it (or an origin label such as
    /// `<inline>`).
    pub file: String,
    /// Where in the file, when known.
    pub location: Option<Location>,
    /// What is wrong, in words.
    pub reason: String,
}

impl fmt::Display for SourceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Some(loc) => write!(f, "{}:{}: {}", self.file, loc, self.reason),
            None => write!(f, "{}: {}", self.file, self.reason),
        }
    }
}

impl std::error::Error for SourceError {}

impl SourceError {
    /// An error at a known place.
    pub fn new(
        file: impl Into<String>,
        location: Option<Location>,
        reason: impl Into<String>,
    ) -> Self {
        Self {
            file: file.into(),
            location,
            reason: reason.into(),
        }
    }

    /// An error about a field of a parsed RON text, located with [`locate`].
    pub fn at_path(file: &str, text: &str, path: &[Seg<'_>], reason: impl Into<String>) -> Self {
        let reason = reason.into();
        let shown = display_path(path);
        let reason = if shown.is_empty() {
            reason
        } else {
            format!("{shown}: {reason}")
        };
        Self::new(file, locate(text, path), reason)
    }

    /// Convert a `ron` parse error (syntax, unknown field, wrong type) into a located error.
    pub fn from_ron(file: &str, err: &ron::error::SpannedError) -> Self {
        let pos = err.span.start;
        let location = (pos.line > 0).then_some(Location {
            line: pos.line,
            col: pos.col.max(1),
        });
        Self::new(file, location, err.code.to_string())
    }

    /// A file that could not be read.
    pub fn io(path: &Path, err: &std::io::Error) -> Self {
        Self::new(
            shown(path).to_string(),
            None,
            format!("cannot read file: {err}"),
        )
    }
}

/// One step of a path into a RON value: a struct field or a list / tuple element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seg<'a> {
    /// A named struct field.
    Field(&'a str),
    /// The n-th element (0-based) of a list or tuple.
    Index(usize),
}

/// Render a path as `sensors[2].x`.
pub fn display_path(path: &[Seg<'_>]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Field(name) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(name);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Find where the value at `path` is written in the RON `text`: for a final field, the field's
/// name; for a final index, the element's first character. Falls back to the deepest part of the
/// path that was found (`None` only if not even the top-level value exists).
///
/// Best effort on purpose: it is used on text that `ron` already parsed, and only to make error
/// messages point at the right line. Wrappers such as `Some(…)`, enum variants `Name(…)` and
/// struct names are stepped through transparently.
pub fn locate(text: &str, path: &[Seg<'_>]) -> Option<Location> {
    walk(text, path).map(|(loc, _)| loc)
}

/// Like [`locate`], but `None` unless the whole path is present in the text (to tell whether an
/// optional field was written at all).
pub fn find(text: &str, path: &[Seg<'_>]) -> Option<Location> {
    walk(text, path).and_then(|(loc, complete)| complete.then_some(loc))
}

/// The location of the deepest part of `path` found, and whether that is all of it.
fn walk(text: &str, path: &[Seg<'_>]) -> Option<(Location, bool)> {
    let tokens = tokenize(text);
    if tokens.is_empty() {
        return None;
    }
    let mut idx = 0usize;
    let mut found = tokens[0].start;
    let mut complete = true;
    for seg in path {
        match step(&tokens, text, idx, *seg) {
            Some((name_at, value_at)) => {
                found = tokens[name_at].start;
                idx = value_at;
            }
            None => {
                complete = false;
                break;
            }
        }
    }
    Some((Location::of_offset(text, found), complete))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tok {
    Ident,
    Open(char),
    Close,
    Comma,
    Colon,
    Atom,
}

#[derive(Clone, Copy, Debug)]
struct Token {
    kind: Tok,
    start: usize,
    end: usize,
}

fn tokenize(text: &str) -> Vec<Token> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        match c {
            b' ' | b'\t' | b'\r' | b'\n' => i += 1,
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                // RON block comments nest.
                let mut depth = 0usize;
                while i < bytes.len() {
                    if bytes[i] == b'/' && bytes.get(i + 1) == Some(&b'*') {
                        depth += 1;
                        i += 2;
                    } else if bytes[i] == b'*' && bytes.get(i + 1) == Some(&b'/') {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
            }
            b'(' | b'[' | b'{' => {
                out.push(Token {
                    kind: Tok::Open(c as char),
                    start: i,
                    end: i + 1,
                });
                i += 1;
            }
            b')' | b']' | b'}' => {
                out.push(Token {
                    kind: Tok::Close,
                    start: i,
                    end: i + 1,
                });
                i += 1;
            }
            b',' => {
                out.push(Token {
                    kind: Tok::Comma,
                    start: i,
                    end: i + 1,
                });
                i += 1;
            }
            b':' => {
                out.push(Token {
                    kind: Tok::Colon,
                    start: i,
                    end: i + 1,
                });
                i += 1;
            }
            b'"' => {
                let start = i;
                i = skip_string(bytes, i + 1);
                out.push(Token {
                    kind: Tok::Atom,
                    start,
                    end: i,
                });
            }
            b'\'' => {
                let start = i;
                i += 1;
                while i < bytes.len() && bytes[i] != b'\'' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                i = (i + 1).min(bytes.len());
                out.push(Token {
                    kind: Tok::Atom,
                    start,
                    end: i,
                });
            }
            b'r' if matches!(bytes.get(i + 1), Some(b'"') | Some(b'#'))
                && raw_string_start(bytes, i + 1).is_some() =>
            {
                let start = i;
                let (hashes, body) = raw_string_start(bytes, i + 1).unwrap_or((0, i + 1));
                i = skip_raw_string(bytes, body, hashes);
                out.push(Token {
                    kind: Tok::Atom,
                    start,
                    end: i,
                });
            }
            b'b' if bytes.get(i + 1) == Some(&b'"') => {
                let start = i;
                i = skip_string(bytes, i + 2);
                out.push(Token {
                    kind: Tok::Atom,
                    start,
                    end: i,
                });
            }
            c if c == b'_' || c.is_ascii_alphabetic() => {
                let start = i;
                // Raw identifiers `r#name` may hold `-`, `.` and `+`.
                if c == b'r' && bytes.get(i + 1) == Some(&b'#') {
                    i += 2;
                    while i < bytes.len()
                        && (bytes[i].is_ascii_alphanumeric() || b"_-.+".contains(&bytes[i]))
                    {
                        i += 1;
                    }
                } else {
                    while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_')
                    {
                        i += 1;
                    }
                }
                let word = &text[start..i];
                let kind = if matches!(word, "true" | "false" | "inf" | "NaN") {
                    Tok::Atom
                } else {
                    Tok::Ident
                };
                out.push(Token {
                    kind,
                    start,
                    end: i,
                });
            }
            _ => {
                // Numbers and anything else: one atom up to the next delimiter.
                let start = i;
                while i < bytes.len() && !b" \t\r\n()[]{},:\"'".contains(&bytes[i]) {
                    if bytes[i] == b'/' && matches!(bytes.get(i + 1), Some(b'/') | Some(b'*')) {
                        break;
                    }
                    i += 1;
                }
                if i == start {
                    i += 1;
                }
                out.push(Token {
                    kind: Tok::Atom,
                    start,
                    end: i,
                });
            }
        }
    }
    out
}

fn skip_string(bytes: &[u8], mut i: usize) -> usize {
    while i < bytes.len() && bytes[i] != b'"' {
        i += if bytes[i] == b'\\' { 2 } else { 1 };
    }
    (i + 1).min(bytes.len())
}

/// `bytes[i..]` after an `r`: `#…#"` → (number of hashes, index after the quote).
fn raw_string_start(bytes: &[u8], mut i: usize) -> Option<(usize, usize)> {
    let mut hashes = 0;
    while bytes.get(i) == Some(&b'#') {
        hashes += 1;
        i += 1;
    }
    (bytes.get(i) == Some(&b'"')).then_some((hashes, i + 1))
}

fn skip_raw_string(bytes: &[u8], mut i: usize, hashes: usize) -> usize {
    while i < bytes.len() {
        if bytes[i] == b'"'
            && bytes[i + 1..]
                .iter()
                .take(hashes)
                .filter(|&&b| b == b'#')
                .count()
                == hashes
        {
            return (i + 1 + hashes).min(bytes.len());
        }
        i += 1;
    }
    bytes.len()
}

/// Index just after the value starting at token `i`.
fn skip_value(tokens: &[Token], mut i: usize) -> usize {
    // An optional identifier (struct name, variant, `Some`) directly followed by a group.
    if i < tokens.len() && tokens[i].kind == Tok::Ident {
        if matches!(tokens.get(i + 1).map(|t| t.kind), Some(Tok::Open(_))) {
            i += 1;
        } else {
            return i + 1;
        }
    }
    match tokens.get(i).map(|t| t.kind) {
        Some(Tok::Open(_)) => {
            let mut depth = 0usize;
            while i < tokens.len() {
                match tokens[i].kind {
                    Tok::Open(_) => depth += 1,
                    Tok::Close => {
                        depth -= 1;
                        if depth == 0 {
                            return i + 1;
                        }
                    }
                    _ => {}
                }
                i += 1;
            }
            tokens.len()
        }
        Some(_) => i + 1,
        None => i,
    }
}

/// The items of the group whose open token is at `open`: for each, (first token, value token),
/// where for `name: value` the first token is the name.
fn items(tokens: &[Token], open: usize) -> Vec<(usize, usize, bool)> {
    let mut out = Vec::new();
    let mut i = open + 1;
    while i < tokens.len() && tokens[i].kind != Tok::Close {
        let first = i;
        let named =
            tokens[i].kind == Tok::Ident && tokens.get(i + 1).map(|t| t.kind) == Some(Tok::Colon);
        let value = if named { i + 2 } else { i };
        out.push((first, value, named));
        i = skip_value(tokens, value);
        if tokens.get(i).map(|t| t.kind) == Some(Tok::Comma) {
            i += 1;
        } else {
            break;
        }
    }
    out
}

/// Step from the value at token `at` into `seg`: returns (token to report, token where the
/// sub-value starts).
fn step(tokens: &[Token], text: &str, at: usize, seg: Seg<'_>) -> Option<(usize, usize)> {
    let mut at = at;
    // Step through wrappers until a group that has the wanted member.
    for _ in 0..8 {
        if tokens.get(at)?.kind == Tok::Ident {
            at += 1;
        }
        if !matches!(tokens.get(at)?.kind, Tok::Open(_)) {
            return None;
        }
        let members = items(tokens, at);
        match seg {
            Seg::Field(name) => {
                if let Some(&(first, value, _)) = members.iter().find(|(first, _, named)| {
                    *named && &text[tokens[*first].start..tokens[*first].end] == name
                }) {
                    return Some((first, value));
                }
            }
            Seg::Index(n) => {
                let is_list = tokens[at].kind == Tok::Open('[');
                // `Name(…)` / `Some(…)` around a single group: step inside rather than index it.
                let single_wrapper = members.len() == 1 && !members[0].2 && {
                    let v = members[0].1;
                    tokens.get(v).map(|t| t.kind) == Some(Tok::Ident)
                        || matches!(tokens.get(v).map(|t| t.kind), Some(Tok::Open(_)))
                };
                if is_list || !single_wrapper {
                    let &(first, value, _) = members.get(n)?;
                    return Some((first, value));
                }
            }
        }
        // Not here: descend through a single unnamed member (`Some(…)`, `Variant((…))`).
        match members.as_slice() {
            [(_, value, false)] => at = *value,
            _ => return None,
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_paths_show_as_they_are_others_quoted() {
        let s = |p: &str| shown(p).to_string();
        for plain in [
            "out/run-corridor-seed2005/map.svg",
            "My Runs/2026-12 (carpet)/données $HOME *'q\"x",
            "C:\\runs\\a.json",
            // A combining accent (a decomposed é, as macOS writes names) prints.
            "cafe\u{301}.ron",
            "-",
        ] {
            assert_eq!(s(plain), plain);
        }
        assert_eq!(s("My Runs/a\nb"), r#""My Runs/a\nb""#);
        assert_eq!(s("out "), r#""out ""#);
        assert_eq!(s(" out"), r#"" out""#);
        assert_eq!(s("a\tb"), r#""a\tb""#);
        assert_eq!(s("a\u{a0}b"), r#""a\u{a0}b""#);
        assert_eq!(s("a\u{200b}b"), r#""a\u{200b}b""#);
        assert_eq!(s("a\u{202e}b"), r#""a\u{202e}b""#);
        assert_eq!(s("x\n\"q\""), r#""x\n\"q\"""#);
        assert_eq!(s(""), r#""""#);
    }

    #[cfg(unix)]
    #[test]
    fn bytes_that_are_not_utf8_show_as_escapes() {
        use std::os::unix::ffi::OsStrExt;
        let p = std::ffi::OsStr::from_bytes(b"runs/bad\xffname'\xe9\n");
        assert_eq!(shown(p).to_string(), r#""runs/bad\xFFname'\xE9\n""#);
    }

    #[test]
    fn non_utf8_text_says_where() {
        let path = std::env::temp_dir().join(format!("hal-read-text-{}.ron", std::process::id()));
        std::fs::write(&path, b"(\n  name: \"p\xffx\",\n)").unwrap();
        let e = read_text(&path).unwrap_err();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("byte 12 (line 2, column 11)"), "{e}");
        let dir = read_text(&std::env::temp_dir()).unwrap_err();
        assert!(!dir.to_string().is_empty());
    }

    const TEXT: &str = r#"// header
(
    name: "paper", // comment with ( and [
    chassis: (length: 0.2, width: 0.18),
    /* block /* nested */ ( */
    sensors: [
        (name: "a", x: 0.0),
        (name: "b", x: 0.1),
    ],
    noise: Some(Custom((slip: 0.5))),
)
"#;

    #[test]
    fn finds_nested_fields_and_indices() {
        let loc = locate(TEXT, &[Seg::Field("chassis"), Seg::Field("width")]).unwrap();
        assert_eq!(loc, Location { line: 4, col: 28 });
        let loc = locate(
            TEXT,
            &[Seg::Field("sensors"), Seg::Index(1), Seg::Field("x")],
        )
        .unwrap();
        assert_eq!(loc, Location { line: 8, col: 21 });
        let loc = locate(TEXT, &[Seg::Field("sensors"), Seg::Index(1)]).unwrap();
        assert_eq!(loc, Location { line: 8, col: 9 });
    }

    #[test]
    fn indexes_inside_a_variant() {
        let t = "(cal: Table([(0.1, 2.0), (0.2, 1.0), (0.3, 1.5)]))";
        let loc = locate(t, &[Seg::Field("cal"), Seg::Index(2)]).unwrap();
        assert_eq!(loc, Location { line: 1, col: 38 });
        let loc = locate(t, &[Seg::Field("cal"), Seg::Index(2), Seg::Index(1)]).unwrap();
        assert_eq!(loc, Location { line: 1, col: 44 });
    }

    #[test]
    fn steps_through_wrappers() {
        let loc = locate(TEXT, &[Seg::Field("noise"), Seg::Field("slip")]).unwrap();
        assert_eq!(loc, Location { line: 10, col: 25 });
    }

    #[test]
    fn falls_back_to_deepest_found() {
        let loc = locate(TEXT, &[Seg::Field("chassis"), Seg::Field("nope")]).unwrap();
        assert_eq!(loc, Location { line: 4, col: 5 });
        assert_eq!(
            find(TEXT, &[Seg::Field("chassis"), Seg::Field("nope")]),
            None
        );
        assert!(find(TEXT, &[Seg::Field("chassis")]).is_some());
    }

    #[test]
    fn display_is_file_line_col_reason() {
        let e = SourceError::at_path(
            "r.ron",
            TEXT,
            &[Seg::Field("chassis"), Seg::Field("width")],
            "must be > 0",
        );
        assert_eq!(e.to_string(), "r.ron:4:28: chassis.width: must be > 0");
    }

    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(num(45.0), "45");
        assert_eq!(num(-0.25), "-0.25");
        assert_eq!(num(1e300), "1e300");
        assert_eq!(num(-1e-300), "-1e-300");
        assert_eq!(num(f64::NAN), "NaN");
    }

    #[test]
    fn offset_to_location_counts_chars() {
        let t = "ab\nçd";
        assert_eq!(Location::of_offset(t, 0), Location { line: 1, col: 1 });
        assert_eq!(Location::of_offset(t, 3), Location { line: 2, col: 1 });
        assert_eq!(Location::of_offset(t, 5), Location { line: 2, col: 2 });
    }
}
