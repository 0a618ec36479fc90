"""Reading a YAML input file strictly: nothing misread, nothing unbounded.

- The file is a regular file (not a directory, FIFO or device) of at most
  :data:`MAX_FILE_BYTES`, readable, and UTF-8 (a UTF-8 byte-order mark is
  allowed). A Latin-1 ``µ`` is refused with its line and column instead of
  being replaced by a character pint then drops ("350 µg" read as 350 g).
- A key given twice in one mapping is an error naming both lines (plain
  ``yaml.safe_load`` keeps the later value silently).
- Nesting deeper than :data:`MAX_DEPTH` and documents whose aliases expand
  to more than :data:`MAX_NODES` nodes ("billion laughs") are refused
  before anything is built from them.
- Integers and floats are only the plain decimal forms; YAML 1.1's
  sexagesimal ``1:30`` (= 90), octal ``010`` (= 8), hexadecimal and
  ``1_000`` stay text, which the value grammar then reads or refuses.

Every refusal is a :class:`~samara_nlp.core.errors.CaseError` naming the
file (``where``) and, where there is one, the line.
"""
from __future__ import annotations

import os
import re
import unicodedata
import stat

import yaml

from .errors import CaseError

MAX_FILE_BYTES = 1_000_000     # the largest shipped case is 6.4 kB
MAX_DEPTH = 32                 # a case nests four levels deep
MAX_NODES = 100_000            # nodes after expanding aliases

_PLAIN_INT = re.compile(r"[-+]?(?:0|[1-9][0-9]*)")
_PLAIN_FLOAT = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)")


class _Refused(Exception):
    def __init__(self, message, mark=None):
        super().__init__(message)
        self.mark = mark


class StrictLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with duplicate keys, depth and alias expansion checked."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Refused(f"at most {MAX_DEPTH} levels of nesting", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":   # '<<' could give a key a second time
                    raise _Refused("each key written out, without YAML merge keys ('<<')", key_node.start_mark)
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:      # an unhashable key: SafeConstructor refuses it below
                    continue
                line = key_node.start_mark.line + 1
                if first is not None:
                    raise _Refused(f"the key {key!r} is given twice (lines {first} and {line}); keep one")
                seen[key] = line
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node):
        text = str(node.value)
        if _PLAIN_INT.fullmatch(text):
            return int(text)
        return text

    def construct_yaml_float(self, node):
        text = str(node.value)
        if _PLAIN_FLOAT.fullmatch(text):
            return super().construct_yaml_float(node)
        return text


StrictLoader.add_constructor("tag:yaml.org,2002:int", StrictLoader.construct_yaml_int)
StrictLoader.add_constructor("tag:yaml.org,2002:float", StrictLoader.construct_yaml_float)


def _expanded_size(node, memo, limit):
    """Nodes in the document with every alias expanded (memoised: aliases share node objects)."""
    key = id(node)
    if key in memo:
        if memo[key] is None:
            raise _Refused("no recursive aliases (an anchor used inside itself)", node.start_mark)
        return memo[key]
    memo[key] = None
    n = 1
    if isinstance(node, yaml.SequenceNode):
        for child in node.value:
            n += _expanded_size(child, memo, limit)
    elif isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            n += _expanded_size(k, memo, limit) + _expanded_size(v, memo, limit)
    if n > limit:
        raise _Refused(f"at most {limit} values after expanding aliases (anchors '&' used by '*')",
                       node.start_mark)
    memo[key] = n
    return n


def refuse_name_not_utf8(path, where: str | None = None) -> None:
    """A file name that is not UTF-8 (Python holds its bytes as lone surrogates): CaseError. Every
    table, JSON and figure of the run would carry it (pyarrow and matplotlib raised a traceback on it)."""
    text = str(path)
    k = next((i for i, ch in enumerate(text) if "\udc80" <= ch <= "\udcff"), None)
    if k is not None:
        raise CaseError(where or text, None, f"a file name in UTF-8 (byte 0x{ord(text[k]) - 0xdc00:02x} at "
                        f"position {k + 1} is not; rename the file)")


def shown(value, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters for a message (a 2 MB cell was a 2 MB error line)."""
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(str(value))} characters)"


def listed(names, limit: int = 20) -> str:
    """Names for a message, the first ``limit`` of them (20 000 column names were a 149 kB line)."""
    names = [str(n) for n in names]
    more = f", ... ({len(names) - limit} more)" if len(names) > limit else ""
    return ", ".join(names[:limit]) + more


def read_text(path, where: str | None = None, *, max_bytes: int = MAX_FILE_BYTES, what: str = "file") -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes``; CaseError otherwise."""
    where = str(path) if where is None else where
    refuse_name_not_utf8(path, where)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise CaseError(where, None, "no such file") from None
    except PermissionError:
        raise CaseError(where, None, f"a readable {what} (permission denied)") from None
    except OSError as exc:
        raise CaseError(where, None, f"a readable {what} ({exc.strerror or exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise CaseError(where, None, f"a {what}, not a directory")
    if not stat.S_ISREG(st.st_mode):
        kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode) or
                stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise CaseError(where, None, f"a regular {what}, not {kind}")
    if st.st_size > max_bytes:
        raise CaseError(where, None, f"a {what} of at most {max_bytes} bytes, not {st.st_size}")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except PermissionError:
        raise CaseError(where, None, f"a readable {what} (permission denied)") from None
    except OSError as exc:
        raise CaseError(where, None, f"a readable {what} ({exc.strerror or exc})") from None
    with os.fdopen(fd, "rb") as fh:
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise CaseError(where, None, f"a {what} of at most {max_bytes} bytes")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise CaseError(where, None, f"UTF-8 text; byte 0x{data[exc.start]:02x} at line {line}, column {col} "
                        "is not UTF-8 (saved as Latin-1 or another code page? save the file as UTF-8)") from None


# what YAML does not allow in a document, even in a comment (C0 controls but tab, LF and CR; DEL;
# C1 controls but NEL; surrogates; U+FFFE, U+FFFF): PyYAML's reader raises on them while it is made
# in a text: line breaks (a block scalar's final newline aside) and invisible format characters (bidi
# overrides, zero-width ones: Unicode category Cf)
_LINE_OR_FORMAT = re.compile("[\r\n\x85\u2028\u2029\u00ad\u0600-\u0605\u061c\u06dd\u070f\u180e"
                             "\u200b-\u200f\u202a-\u202e\u2060-\u2064\u2066-\u206f\ufeff\ufff9-\ufffb]")
CONTROL_CHARACTERS = "\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x84\x86-\x9f\ufffe\uffff"   # a character class's body
_CONTROL = re.compile(f"[{CONTROL_CHARACTERS}\ud800-\udfff]")


def _check_characters(text: str, where: str):
    m = _CONTROL.search(text)
    if m is not None:
        line = text.count("\n", 0, m.start()) + 1
        col = m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1
        raise CaseError(where, None, f"text without control characters; U+{ord(m.group()):04X} at line {line}, "
                        f"column {col} (not allowed in YAML, not even in a comment)")


def _check_strings(v, where, path):
    """No control character or surrogate inside a key or a text, where a double-quoted escape ("\\e",
    "\\ud800") put it after the text's own check: a title with ESC sequences reached the terminal, a lone
    surrogate was a traceback of the first print."""
    if isinstance(v, dict):
        for k, x in v.items():
            _check_strings(k, where, path)
            _check_strings(x, where, path + (str(k),))
    elif isinstance(v, list):
        for i, x in enumerate(v):
            _check_strings(x, where, path + (str(i),))
    elif isinstance(v, str):
        m = _CONTROL.search(v)
        if m is not None:
            raise CaseError(where, ".".join(path) or None, f"text without control characters or surrogates; "
                            f"U+{ord(m.group()):04X} at character {m.start() + 1} (from an escape in quotes)")
        m = _LINE_OR_FORMAT.search(v.rstrip("\n"))
        if m is not None:
            # a "\r" in a title overwrote the printed line, a "\n" in a source forged a row of `show`'s
            # table, U+202E reversed what followed: one line of visible text each
            raise CaseError(where, ".".join(path) or None, f"one line of visible text; U+{ord(m.group()):04X} "
                            f"({unicodedata.name(m.group(), 'a line break')}) at character {m.start() + 1}")


def load_yaml(text: str, where: str):
    """One YAML document, read with :class:`StrictLoader`; CaseError naming the line on any problem."""
    _check_characters(text, where)
    loader = StrictLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _expanded_size(node, {}, MAX_NODES)
        doc = loader.construct_document(node)
        _check_strings(doc, where, ())
        return doc
    except _Refused as exc:
        at = f" (line {exc.mark.line + 1})" if exc.mark is not None else ""
        raise CaseError(where, None, f"{exc}{at}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise CaseError(where, None, f"valid YAML{at}: {problem}") from None
    except RecursionError:
        raise CaseError(where, None, f"at most {MAX_DEPTH} levels of nesting") from None
    finally:
        loader.dispose()
