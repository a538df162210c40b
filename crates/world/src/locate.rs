//! Finding where the items of a world file are written, so that validation errors can point at
//! the line and column of the offending vertex (serde gives values, not places).
//!
//! This is a small RON tokenizer (comments, strings, raw strings and identifiers are understood)
//! plus a walk over the top-level fields of the `World( … )` struct. It is only run on text that
//! already parsed, and it never fails: whatever it cannot find is simply `None`.

use crate::error::SourcePos;

/// Where the parts of a world file start.
#[derive(Debug, Default)]
pub(crate) struct SourceMap {
    pub(crate) name: Option<SourcePos>,
    pub(crate) boundary: Option<SourcePos>,
    pub(crate) boundary_vertices: Vec<SourcePos>,
    pub(crate) islands: Option<SourcePos>,
    /// For each island: where its list starts, and where each vertex starts.
    pub(crate) island_lists: Vec<(SourcePos, Vec<SourcePos>)>,
    pub(crate) start: Option<SourcePos>,
    pub(crate) start_wall: Option<SourcePos>,
    pub(crate) start_corner: Option<SourcePos>,
}

impl SourceMap {
    /// Scan `text`.
    pub(crate) fn scan(text: &str) -> SourceMap {
        let tokens = tokenize(text);
        let mut map = SourceMap::default();
        Walker {
            tokens: &tokens,
            at: 0,
        }
        .world(&mut map);
        map
    }

    pub(crate) fn boundary_vertex(&self, v: usize) -> Option<SourcePos> {
        self.boundary_vertices.get(v).copied().or(self.boundary)
    }

    pub(crate) fn island(&self, i: usize) -> Option<SourcePos> {
        self.island_lists.get(i).map(|l| l.0).or(self.islands)
    }

    pub(crate) fn island_vertex(&self, i: usize, v: usize) -> Option<SourcePos> {
        self.island_lists
            .get(i)
            .and_then(|l| l.1.get(v).copied())
            .or_else(|| self.island(i))
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Open(char),
    Close,
    Ident(String),
    Colon,
    Comma,
    /// Numbers, strings, chars and anything else that is a value on its own.
    Atom,
}

/// Tokens with the place they start at.
fn tokenize(text: &str) -> Vec<(Tok, SourcePos)> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    let mut line = 1;
    let mut col = 1;
    // Advance over chars[i], keeping line and column.
    macro_rules! bump {
        () => {{
            if chars[i] == '\n' {
                line += 1;
                col = 1;
            } else {
                col += 1;
            }
            i += 1;
        }};
    }
    while i < chars.len() {
        let c = chars[i];
        let pos = SourcePos { line, col };
        let next = chars.get(i + 1).copied();
        if c.is_whitespace() {
            bump!();
        } else if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                bump!();
            }
        } else if c == '/' && next == Some('*') {
            // RON block comments nest.
            let mut depth = 0usize;
            while i < chars.len() {
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    depth += 1;
                    bump!();
                    bump!();
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    bump!();
                    bump!();
                    if depth == 0 {
                        break;
                    }
                } else {
                    bump!();
                }
            }
        } else if c == '"' || (c == 'b' && next == Some('"')) {
            if c == 'b' {
                bump!();
            }
            bump!(); // opening quote
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' && i + 1 < chars.len() {
                    bump!();
                }
                bump!();
            }
            if i < chars.len() {
                bump!();
            }
            out.push((Tok::Atom, pos));
        } else if (c == 'r' || c == 'b') && is_raw_string_start(&chars, i) {
            if c == 'b' {
                bump!();
            }
            bump!(); // r
            let mut hashes = 0;
            while i < chars.len() && chars[i] == '#' {
                hashes += 1;
                bump!();
            }
            if i < chars.len() {
                bump!(); // opening quote
            }
            'raw: while i < chars.len() {
                if chars[i] == '"' && (1..=hashes).all(|k| chars.get(i + k) == Some(&'#')) {
                    for _ in 0..=hashes {
                        bump!();
                    }
                    break 'raw;
                }
                bump!();
            }
            out.push((Tok::Atom, pos));
        } else if c == '\'' {
            bump!();
            while i < chars.len() && chars[i] != '\'' {
                if chars[i] == '\\' && i + 1 < chars.len() {
                    bump!();
                }
                bump!();
            }
            if i < chars.len() {
                bump!();
            }
            out.push((Tok::Atom, pos));
        } else if c == 'r' && next == Some('#') {
            // Raw identifier r#name.
            bump!();
            bump!();
            let mut name = String::new();
            while i < chars.len() && is_ident_char(chars[i]) {
                name.push(chars[i]);
                bump!();
            }
            out.push((Tok::Ident(name), pos));
        } else if c.is_alphabetic() || c == '_' {
            let mut name = String::new();
            while i < chars.len() && is_ident_char(chars[i]) {
                name.push(chars[i]);
                bump!();
            }
            out.push((Tok::Ident(name), pos));
        } else if c.is_ascii_digit() || c == '-' || c == '+' || c == '.' {
            let mut prev = ' ';
            bump!();
            while i < chars.len() {
                let d = chars[i];
                let exponent_sign = (d == '-' || d == '+') && (prev == 'e' || prev == 'E');
                if d.is_alphanumeric() || d == '.' || d == '_' || exponent_sign {
                    prev = d;
                    bump!();
                } else {
                    break;
                }
            }
            out.push((Tok::Atom, pos));
        } else {
            let tok = match c {
                '(' | '[' | '{' => Tok::Open(c),
                ')' | ']' | '}' => Tok::Close,
                ':' => Tok::Colon,
                ',' => Tok::Comma,
                _ => Tok::Atom,
            };
            bump!();
            out.push((tok, pos));
        }
    }
    out
}

fn is_ident_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// `r"`, `r#"`, `r##"`…, optionally after `b`.
fn is_raw_string_start(chars: &[char], mut i: usize) -> bool {
    if chars.get(i) == Some(&'b') {
        i += 1;
    }
    if chars.get(i) != Some(&'r') {
        return false;
    }
    i += 1;
    while chars.get(i) == Some(&'#') {
        i += 1;
    }
    chars.get(i) == Some(&'"')
}

/// Whether `text` holds nothing but whitespace and comments.
pub(crate) fn is_blank(text: &str) -> bool {
    tokenize(text).is_empty()
}

/// The item of a world file that the place `pos` is in (`islands`, `boundary vertex 4`,
/// `island 0 vertex 2`, `start.corner`), for a syntax or type error that `ron` reports with a
/// place but no name. `None` outside every field (before `World(`, at its closing bracket, at the
/// end of the text, or on a field's name, which `ron`'s message then names itself).
pub(crate) fn item_at(text: &str, pos: SourcePos) -> Option<String> {
    /// An open bracket: for a struct, the field being read; for a list, the element's index.
    struct Frame {
        list: bool,
        field: Option<String>,
        index: usize,
    }
    let tokens = tokenize(text);
    let mut stack: Vec<Frame> = Vec::new();
    for (k, (tok, at)) in tokens.iter().enumerate() {
        if *at >= pos {
            return describe(&stack, tok);
        }
        match tok {
            Tok::Open(c) => stack.push(Frame {
                list: *c == '[',
                field: None,
                index: 0,
            }),
            Tok::Close => {
                stack.pop();
            }
            Tok::Comma => {
                if let Some(top) = stack.last_mut() {
                    top.index += 1;
                    top.field = None;
                }
            }
            Tok::Ident(name) if matches!(tokens.get(k + 1), Some((Tok::Colon, _))) => {
                if let Some(top) = stack.last_mut().filter(|f| !f.list) {
                    top.field = Some(name.clone());
                }
            }
            _ => {}
        }
    }
    return None;

    fn describe(stack: &[Frame], at: &Tok) -> Option<String> {
        let closing = *at == Tok::Close;
        // At the closing bracket of the world, no field is being read.
        let field = stack
            .first()
            .filter(|_| !(closing && stack.len() == 1))?
            .field
            .clone()?;
        // Inside a list (not at its closing bracket): the element's index.
        let element = |depth: usize| {
            stack
                .get(depth)
                .filter(|f| f.list && !(closing && stack.len() == depth + 1))
                .map(|f| f.index)
        };
        Some(match field.as_str() {
            "boundary" => match element(1) {
                Some(v) => format!("boundary vertex {v}"),
                None => field,
            },
            "islands" => match (element(1), element(2)) {
                (Some(i), Some(v)) => format!("island {i} vertex {v}"),
                (Some(i), None) => format!("island {i}"),
                _ => field,
            },
            "start" => match stack.get(1).and_then(|f| f.field.as_deref()) {
                Some(sub) if !(closing && stack.len() == 2) => format!("start.{sub}"),
                _ => field,
            },
            _ => field,
        })
    }
}

struct Walker<'t> {
    tokens: &'t [(Tok, SourcePos)],
    at: usize,
}

impl Walker<'_> {
    fn peek(&self) -> Option<&(Tok, SourcePos)> {
        self.tokens.get(self.at)
    }

    fn peek_tok(&self) -> Option<&Tok> {
        self.peek().map(|t| &t.0)
    }

    fn bump(&mut self) -> Option<&(Tok, SourcePos)> {
        let t = self.tokens.get(self.at);
        self.at += 1;
        t
    }

    fn eat(&mut self, tok: &Tok) -> bool {
        if self.peek_tok() == Some(tok) {
            self.at += 1;
            true
        } else {
            false
        }
    }

    /// `World( field: value, … )` with an optional struct name.
    fn world(&mut self, map: &mut SourceMap) {
        if matches!(self.peek_tok(), Some(Tok::Ident(_))) {
            self.at += 1;
        }
        if !self.eat(&Tok::Open('(')) {
            return;
        }
        self.fields(|w, field, pos| match field {
            "name" => {
                map.name = Some(pos);
                w.skip_value();
            }
            "boundary" => {
                map.boundary = Some(pos);
                map.boundary_vertices = w.list_items(|w| w.skip_value());
            }
            "islands" => {
                map.islands = Some(pos);
                let mut lists = Vec::new();
                w.list_items(|w| {
                    let start = w.peek().map(|t| t.1);
                    let vertices = w.list_items(|w| w.skip_value());
                    if let Some(start) = start {
                        lists.push((start, vertices));
                    }
                });
                map.island_lists = lists;
            }
            "start" => {
                map.start = Some(pos);
                if matches!(w.peek_tok(), Some(Tok::Ident(_))) {
                    w.at += 1;
                }
                if w.eat(&Tok::Open('(')) {
                    w.fields(|w, field, pos| {
                        match field {
                            "wall" => map.start_wall = Some(pos),
                            "corner" => map.start_corner = Some(pos),
                            _ => {}
                        }
                        w.skip_value();
                    });
                } else {
                    w.skip_value();
                }
            }
            _ => w.skip_value(),
        });
    }

    /// After an opening `(`: `ident: value` pairs up to the closing bracket. `visit` gets the
    /// field name and where its value starts, and must consume the value.
    fn fields(&mut self, mut visit: impl FnMut(&mut Self, &str, SourcePos)) {
        loop {
            match self.bump().cloned() {
                Some((Tok::Ident(name), _)) => {
                    if !self.eat(&Tok::Colon) {
                        return;
                    }
                    let Some(pos) = self.peek().map(|t| t.1) else {
                        return;
                    };
                    let before = self.at;
                    visit(self, &name, pos);
                    if self.at == before {
                        self.skip_value();
                    }
                    self.eat(&Tok::Comma);
                }
                Some((Tok::Comma, _)) => {}
                _ => return, // Close, end of text, or something unexpected
            }
        }
    }

    /// A `[ … ]` list: calls `item` on each element, returns where each starts.
    fn list_items(&mut self, mut item: impl FnMut(&mut Self)) -> Vec<SourcePos> {
        let mut starts = Vec::new();
        if !self.eat(&Tok::Open('[')) {
            self.skip_value();
            return starts;
        }
        loop {
            match self.peek().cloned() {
                None => return starts,
                Some((Tok::Close, _)) => {
                    self.at += 1;
                    return starts;
                }
                Some((Tok::Comma, _)) => self.at += 1,
                Some((_, pos)) => {
                    starts.push(pos);
                    let before = self.at;
                    item(self);
                    if self.at == before {
                        self.at += 1;
                    }
                }
            }
        }
    }

    /// Skip one value: an atom, an identifier (optionally followed by a bracketed group, as in
    /// `Island(0)` or `Some(…)`), or a bracketed group.
    fn skip_value(&mut self) {
        match self.bump().map(|t| &t.0) {
            Some(Tok::Ident(_)) => {
                if matches!(self.peek_tok(), Some(Tok::Open(_))) {
                    self.at += 1;
                    self.skip_group();
                }
            }
            Some(Tok::Open(_)) => self.skip_group(),
            _ => {}
        }
    }

    /// After an opening bracket: skip to just after its matching close.
    fn skip_group(&mut self) {
        let mut depth = 1usize;
        while let Some((tok, _)) = self.bump() {
            match tok {
                Tok::Open(_) => depth += 1,
                Tok::Close => {
                    depth -= 1;
                    if depth == 0 {
                        return;
                    }
                }
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(line: usize, col: usize) -> SourcePos {
        SourcePos { line, col }
    }

    #[test]
    fn finds_vertices_islands_and_start() {
        let text = r#"// comment with ( and [ and "
World(
    name: "a (tricky) \"name\" [",
    /* block /* nested ) */ ] */
    boundary: [(0.0, 0.0), ( 4.0, -1e-3 ),
      (4.0, 3.0)],
    islands: [ [(1, 1), (2, 1), (2, 2)], [] ],
    start: (wall: Island(0), corner: 2, side: Left),
)"#;
        let map = SourceMap::scan(text);
        assert_eq!(map.name, Some(p(3, 11)));
        assert_eq!(map.boundary, Some(p(5, 15)));
        assert_eq!(map.boundary_vertices, vec![p(5, 16), p(5, 28), p(6, 7)]);
        assert_eq!(map.islands, Some(p(7, 14)));
        assert_eq!(map.island_lists.len(), 2);
        assert_eq!(map.island_lists[0].0, p(7, 16));
        assert_eq!(map.island_lists[0].1, vec![p(7, 17), p(7, 25), p(7, 33)]);
        assert_eq!(map.island_lists[1], (p(7, 42), vec![]));
        assert_eq!(map.start, Some(p(8, 12)));
        assert_eq!(map.start_wall, Some(p(8, 19)));
        assert_eq!(map.start_corner, Some(p(8, 38)));
        assert_eq!(map.island_vertex(0, 2), Some(p(7, 33)));
        assert_eq!(map.island_vertex(0, 9), Some(p(7, 16)));
        assert_eq!(map.boundary_vertex(7), Some(p(5, 15)));
    }

    #[test]
    fn raw_strings_and_unnamed_struct() {
        let text = "(name: r#\"x\"(\"#, boundary: [(0,0),(1,0)])";
        let map = SourceMap::scan(text);
        assert_eq!(map.boundary_vertices, vec![p(1, 29), p(1, 35)]);
    }

    #[test]
    fn names_the_item_at_a_place() {
        let text = "World(\n  name: 3,\n  boundary: [(0, 0), 2.5, (1, 2, 3)],\n  islands: [[(1, 1)], [(2, 2), x]],\n  start: (corner: \"0\"),\n)";
        let at = |line, col| item_at(text, p(line, col));
        assert_eq!(at(2, 9).as_deref(), Some("name"));
        assert_eq!(at(3, 22).as_deref(), Some("boundary vertex 1"));
        assert_eq!(at(3, 34).as_deref(), Some("boundary vertex 2"));
        assert_eq!(at(3, 36).as_deref(), Some("boundary"));
        assert_eq!(at(4, 25).as_deref(), Some("island 1 vertex 0"));
        assert_eq!(at(4, 32).as_deref(), Some("island 1 vertex 1"));
        assert_eq!(at(4, 33).as_deref(), Some("island 1"));
        assert_eq!(at(5, 19).as_deref(), Some("start.corner"));
        assert_eq!(at(2, 3), None); // a field's name
        assert_eq!(at(6, 1), None); // the world's closing bracket
        assert_eq!(at(9, 1), None); // past the end
        assert_eq!(item_at("islands: 3", p(1, 10)), None); // no `World(`
    }

    #[test]
    fn never_panics_on_garbage() {
        for text in [
            "",
            "(",
            "World(boundary: [(",
            "/* unclosed",
            "\"",
            "r#\"",
            "'",
            "(a:",
        ] {
            let _ = SourceMap::scan(text);
            let _ = item_at(text, p(1, 2));
        }
    }
}
