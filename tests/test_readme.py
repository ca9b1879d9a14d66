"""The README's quick start runs and prints what the README says it prints."""
import contextlib
import io
import pathlib
import re

README = pathlib.Path(__file__).resolve().parent.parent / "README.md"


def _blocks_after(text, heading):
    section = text[text.index(heading):]
    return re.findall(r"```(?:python)?\n(.*?)```", section, flags=re.S)


def test_quick_start_prints_its_documented_results():
    code, printed = _blocks_after(README.read_text(encoding="utf-8"), "## Quick start")[:2]
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        exec(compile(code, "README quick start", "exec"), {})
    assert out.getvalue().split() == printed.split()
