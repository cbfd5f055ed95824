"""Text from outside (a robot file's name and description, URDF names, paths) printed into
generated code only as escaped data, one function per context it can land in.

The renderer wraps every such string in ``Untrusted``; the templates' environment escapes an
``Untrusted`` value for its backend's comment context whenever a template prints it, and the
filters ``c_string`` and ``py_string`` give the literal forms. A template cannot print such a
value raw by forgetting: that would need an explicit ``|trusted``, which no template uses.

Every context shows the text on one line, with control characters and non-printable or
invisible Unicode (bidirectional overrides, zero-width characters: the "Trojan Source" class)
written as escapes, so what a reviewer reads in the generated file is what the compiler sees.
"""

from __future__ import annotations

import unicodedata

__all__ = ["Untrusted", "c_comment", "one_line", "c_string", "py_comment", "py_docstring", "py_string", "visible"]


class Untrusted(str):
    """A string from an input file: printed into generated text only through an escaper."""

    __slots__ = ()


def _shown(ch: str) -> bool:
    """A character that may stand in generated text as itself: printable, and not a format
    character (category Cf holds the bidirectional controls and the zero-width ones)."""
    return ch == " " or (ch.isprintable() and unicodedata.category(ch) != "Cf")


def visible(text: str) -> str:
    """The text on one line, every other character as an escape: \\n, \\t, \\r, \\xNN for other
    control characters below U+0100, \\uXXXX or \\UXXXXXXXX above, and a backslash as \\\\."""
    out = []
    for ch in text:
        if ch == "\\":
            out.append("\\\\")
        elif _shown(ch):
            out.append(ch)
        elif ch in "\n\t\r":
            out.append({"\n": "\\n", "\t": "\\t", "\r": "\\r"}[ch])
        else:
            o = ord(ch)
            out.append(f"\\x{o:02x}" if o < 0x100 else f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}")
    return "".join(out)


def one_line(text: str) -> str:
    """A message for a terminal: its lines joined by spaces, and any other control or
    invisible character (an escape sequence in a file name, say) written as an escape, so an
    input file cannot move the cursor, recolour or hide text. Backslashes are left as they are."""
    return visible(" ".join(text.split("\n"))).replace("\\\\", "\\")


def c_comment(text: str) -> str:
    """Safe inside a C block comment and a line comment: one line, no ``*/`` or ``/*``, no
    trigraph (``??/`` is a backslash, and a backslash before a line break splices the next
    line into a line comment): a backslash is written ``\\x5c``, never as itself."""
    s = visible(text).replace("\\\\", "\\x5c").replace("*/", "*\\/").replace("/*", "/\\*")
    while "??" in s:  # "???" leaves "?\??" after one pass
        s = s.replace("??", "?\\?")
    return s


def c_string(text: str) -> str:
    """A C string literal (with its quotes) holding the text's UTF-8 bytes: printable ASCII
    as itself, everything else as a three-digit octal escape (a hex escape would swallow the
    digits after it), ``?`` after ``?`` escaped against trigraphs."""
    out = ['"']
    prev = ""
    for b in text.encode("utf-8", "surrogatepass"):
        ch = chr(b)
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch == "?" and prev == "?":
            out.append("\\?")
        elif 0x20 <= b < 0x7F:
            out.append(ch)
        else:
            out.append(f"\\{b:03o}")
        prev = ch
    out.append('"')
    return "".join(out)


def py_docstring(text: str) -> str:
    """Safe inside a (non-raw) triple-quoted Python docstring and reads as the text: one line,
    backslashes doubled, every double quote escaped (no quote run can close the string)."""
    return visible(text).replace('"', '\\"')


def py_comment(text: str) -> str:
    """Safe after a ``#``: one line, every invisible character escaped."""
    return visible(text)


def py_string(text: str) -> str:
    """A Python string literal (with its quotes) whose value is the text."""
    body = visible(text).replace("'", "\\'")
    return f"'{body}'"
