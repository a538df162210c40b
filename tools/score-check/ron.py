"""A small reader for the RON files cornerbot attaches to its logs (scenario, world, robot).

Only what those files use: structs and tuples `Name( … )` / `( … )` with `key: value` fields or
positional values, lists `[ … ]`, strings (with escapes, and raw strings `r#"…"#`), numbers,
`true`/`false`, bare identifiers (unit enum variants), `//` and nested `/* */` comments, and a
leading byte order mark. Written from the RON syntax, not from cornerbot's serde types, so that
the score check does not share the Rust code's reading of a file.

`parse(text)` returns plain Python values: a list for `[ … ]`, a `Node` for anything in
parentheses or a bare identifier. Errors are `RonError` with the line and column.
"""

import re


class RonError(ValueError):
    """A syntax error, with its 1-based line and column."""


class Node:
    """`Name( … )`, `( … )` or a bare `Name`: `name` (or None), `fields` (dict, for `key: value`
    contents) and `items` (list, for positional contents)."""

    def __init__(self, name, fields=None, items=None):
        self.name = name
        self.fields = fields or {}
        self.items = items or []

    def get(self, key, default=None):
        return self.fields.get(key, default)

    def __repr__(self):
        return f"Node({self.name!r}, {self.fields!r}, {self.items!r})"


_NUMBER = re.compile(r"[+-]?(?:inf|NaN|(?:\d[\d_]*)?(?:\.\d[\d_]*)?(?:[eE][+-]?\d+)?)")
_IDENT = re.compile(r"r#[A-Za-z_][A-Za-z0-9_\-]*|[A-Za-z_][A-Za-z0-9_]*")


class _Parser:
    def __init__(self, text):
        self.s = text.lstrip("\ufeff")
        self.i = 0

    def error(self, what):
        line = self.s.count("\n", 0, self.i) + 1
        col = self.i - (self.s.rfind("\n", 0, self.i) + 1) + 1
        raise RonError(f"{line}:{col}: {what}")

    def skip(self):
        s = self.s
        while self.i < len(s):
            c = s[self.i]
            if c in " \t\r\n":
                self.i += 1
            elif s.startswith("//", self.i):
                j = s.find("\n", self.i)
                self.i = len(s) if j < 0 else j + 1
            elif s.startswith("/*", self.i):
                depth, self.i = 1, self.i + 2
                while depth:
                    if self.i >= len(s):
                        self.error("unterminated block comment")
                    if s.startswith("/*", self.i):
                        depth, self.i = depth + 1, self.i + 2
                    elif s.startswith("*/", self.i):
                        depth, self.i = depth - 1, self.i + 2
                    else:
                        self.i += 1
            else:
                break

    def peek(self):
        self.skip()
        return self.s[self.i] if self.i < len(self.s) else ""

    def expect(self, c):
        if self.peek() != c:
            self.error(f"expected {c!r}")
        self.i += 1

    def string(self):
        s = self.s
        if s.startswith("r", self.i):
            m = re.compile(r'r(#*)"').match(s, self.i)
            end = '"' + m.group(1)
            j = s.find(end, m.end())
            if j < 0:
                self.error("unterminated raw string")
            self.i = j + len(end)
            return s[m.end():j]
        self.i += 1
        out = []
        while True:
            if self.i >= len(s):
                self.error("unterminated string")
            c = s[self.i]
            if c == '"':
                self.i += 1
                return "".join(out)
            if c == "\\":
                e = s[self.i + 1:self.i + 2]
                simple = {"n": "\n", "t": "\t", "r": "\r", "0": "\0", "\\": "\\", '"': '"', "'": "'"}
                if e in simple:
                    out.append(simple[e])
                    self.i += 2
                elif e == "u":
                    m = re.compile(r"\\u\{([0-9a-fA-F]+)\}").match(s, self.i)
                    if not m:
                        self.error("bad unicode escape")
                    out.append(chr(int(m.group(1), 16)))
                    self.i = m.end()
                else:
                    self.error(f"unknown escape \\{e}")
            else:
                out.append(c)
                self.i += 1

    def value(self):
        c = self.peek()
        s = self.s
        if c == "":
            self.error("unexpected end of file")
        if c == '"' or re.compile(r'r#*"').match(s, self.i):
            return self.string()
        if c == "[":
            self.i += 1
            items = []
            while self.peek() != "]":
                items.append(self.value())
                if self.peek() == ",":
                    self.i += 1
                elif self.peek() != "]":
                    self.error("expected ',' or ']'")
            self.i += 1
            return items
        if c == "(":
            return self.body(None)
        if c in "+-.0123456789" or s.startswith(("inf", "NaN"), self.i):
            m = _NUMBER.match(s, self.i)
            text = m.group(0).replace("_", "")
            if not text or text in "+-":
                self.error("bad number")
            self.i = m.end()
            try:
                return int(text) if re.fullmatch(r"[+-]?\d+", text) else float(text)
            except ValueError:
                self.error(f"bad number {text!r}")
        m = _IDENT.match(s, self.i)
        if not m:
            self.error(f"unexpected {c!r}")
        self.i = m.end()
        name = m.group(0)
        if name.startswith("r#"):
            name = name[2:]
        if name == "true":
            return True
        if name == "false":
            return False
        if self.peek() == "(":
            return self.body(name)
        return Node(name)

    def body(self, name):
        self.expect("(")
        fields, items = {}, []
        while self.peek() != ")":
            save = self.i
            m = _IDENT.match(self.s, self.i)
            keyed = False
            if m:
                self.i = m.end()
                if self.peek() == ":":
                    self.i += 1
                    key = m.group(0)
                    fields[key[2:] if key.startswith("r#") else key] = self.value()
                    keyed = True
                else:
                    self.i = save
            if not keyed:
                items.append(self.value())
            if self.peek() == ",":
                self.i += 1
            elif self.peek() != ")":
                self.error("expected ',' or ')'")
        self.i += 1
        return Node(name, fields, items)


def parse(text):
    """The value of a whole RON document."""
    p = _Parser(text)
    v = p.value()
    if p.peek() != "":
        p.error("trailing characters after the value")
    return v


def unwrap_some(v):
    """`Some(x)` → x (RON's implicit_some lets files write either)."""
    if isinstance(v, Node) and v.name == "Some" and len(v.items) == 1 and not v.fields:
        return v.items[0]
    return v
