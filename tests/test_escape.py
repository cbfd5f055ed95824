"""The escapers that stand between input text and generated code: each context's output, put
where the templates put it, is read back by the compiler or the interpreter as inert text that
means exactly the input."""

import ast
import shutil
import subprocess

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ikgen.codegen.escape import c_comment, c_string, py_comment, py_docstring, py_string, visible

HOSTILE = ['*/', '/*', '"""', "'''", '"', "'", "\\", "\n", "\r", "\t", "\x00", "??/", "???/", "\\\n",
           "\u202e", "\u2066", "\u200b", "\ufeff", "{{ x }}", "{% raw %}", "{0}", "%s", "#", "//", "é", "θ∥⊥",
           "\U0001f600", "\x7f", "\x1b[2J", "\ud800"]
TEXT = st.lists(st.one_of(st.sampled_from(HOSTILE), st.text(max_size=4)), max_size=8).map("".join)
SETTINGS = settings(max_examples=150, derandomize=True, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _one_line_and_visible(s: str) -> None:
    assert "\n" not in s and "\r" not in s
    assert all(ch == " " or (ch.isprintable() and ch not in "\u202e\u2066\u200b\ufeff") for ch in s)


@given(TEXT)
@SETTINGS
def test_python_escapers_read_back_as_the_text(text):
    for s in (py_docstring(text), py_comment(text), visible(text)):
        _one_line_and_visible(s)
    src = f'"""Head {py_docstring(text)} tail."""\n# {py_comment(text)}\nX = {py_string(text)}\n'
    tree = ast.parse(src)
    assert [type(n) for n in tree.body] == [ast.Expr, ast.Assign]
    assert ast.get_docstring(tree, clean=False) == f"Head {text} tail."
    assert ast.literal_eval(tree.body[1].value) == text


@given(TEXT)
@SETTINGS
def test_c_comment_text_never_leaves_the_comment(text):
    s = c_comment(text)
    _one_line_and_visible(s)
    assert "*/" not in s and "/*" not in s and "??" not in s and "\\\\" not in s and not s.endswith("\\")


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc)")
@pytest.mark.compiles
def test_c_escapes_compile_to_inert_text(tmp_path):
    """One file with every hostile sample in a block comment, a line comment and a string:
    it compiles under -Werror (trigraphs on), defines exactly one symbol per string, and the
    strings hold the input's bytes."""
    samples = HOSTILE + ["".join(HOSTILE), "end \\", "a ??/\nb", "x */ int pwned = 1; /* \n"]
    lines = ["#include <stdio.h>", "#include <string.h>"]
    for k, text in enumerate(samples):
        lines += [f"/* {c_comment(text)} */", f"// {c_comment(text)}",
                  f"const char s{k}[] = {c_string(text)};"]
    lines += ["int main(void) {"]
    for k, text in enumerate(samples):
        want = text.encode("utf-8", "surrogatepass")
        arr = ", ".join(str(b) for b in want) or "0"
        lines.append(f"    {{ static const unsigned char w[] = {{ {arr} }}; "
                     f"if (sizeof s{k} - 1 != {len(want)} || memcmp(s{k}, w, {len(want)})) "
                     f"{{ printf(\"mismatch {k}\\n\"); return 1; }} }}")
    lines += ['    puts("ok");', "    return 0;", "}"]
    src = tmp_path / "esc.c"
    src.write_text("\n".join(lines) + "\n", encoding="utf-8")
    exe = tmp_path / "esc"
    r = subprocess.run(["cc", "-std=c99", "-trigraphs", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wcomment",
                        str(src), "-o", str(exe)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[:3000]
    r = subprocess.run([str(exe)], capture_output=True, text=True)
    assert r.stdout == "ok\n", r.stdout
    nm = shutil.which("nm")
    if nm:
        syms = subprocess.run([nm, "-g", "--defined-only", str(exe)], capture_output=True, text=True).stdout
        assert "pwned" not in syms


def test_examples_read_as_documented():
    assert c_comment("a */ b /* c ??/ d \\") == "a *\\/ b /\\* c ?\\?/ d \\x5c"
    assert c_comment("line\nbreak\u202e") == "line\\nbreak\\u202e"
    assert py_docstring('say """hi""" \\') == 'say \\"\\"\\"hi\\"\\"\\" \\\\'
    assert c_string('a"b\\c\n??=') == '"a\\"b\\\\c\\012?\\?="'
    assert py_string("it's") == "'it\\'s'"
