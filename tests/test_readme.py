"""The README's example output is produced by the code, so it cannot go stale.

Every fenced ```text block of README.md whose first line is ``$ machdyn ...`` is a command
and (some of) what it prints: the command runs through ``machdyn.cli.main`` and every line
shown below it must appear in the real output, in the same order (trailing whitespace
ignored). A block may hold several commands, each starting with ``$ ``. When this fails
after an intended change, run the command and paste its output into the README.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from machdyn.cli import main

README = Path(__file__).parents[1] / "README.md"
ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


def _blocks() -> list[str]:
    text = README.read_text(encoding="utf-8")
    blocks = re.findall(r"^```text[ \t]*\n(.*?)^```", text, flags=re.M | re.S)
    return [b for b in blocks if b.startswith("$ machdyn")]


def _commands() -> list[tuple[list[str], list[str]]]:
    """``(argv after 'machdyn', expected lines)`` for every ``$ machdyn`` line."""
    out: list[tuple[list[str], list[str]]] = []
    for block in _blocks():
        for line in block.splitlines():
            if line.startswith("$ "):
                argv = shlex.split(line[2:])
                assert argv[0] == "machdyn", f"README command {line!r} is not machdyn's"
                out.append((argv[1:], []))
            elif line.strip():
                out[-1][1].append(line.rstrip())
    return out


COMMANDS = _commands()


def test_readme_has_example_output():
    assert COMMANDS, "README.md has no ```text block starting with '$ machdyn'"
    assert all(expected for _, expected in COMMANDS), "a README command shows no output"


@pytest.mark.parametrize("argv, expected", COMMANDS,
                         ids=[" ".join(argv) for argv, _ in COMMANDS])
def test_readme_output_is_what_the_command_prints(argv, expected, capsys, monkeypatch):
    # a wide, colourless terminal so that rich neither wraps the table rows nor adds escapes
    monkeypatch.setenv("COLUMNS", "200")
    monkeypatch.setenv("NO_COLOR", "1")
    monkeypatch.delenv("FORCE_COLOR", raising=False)
    monkeypatch.setenv("TERM", "dumb")
    code = main(list(argv))
    captured = capsys.readouterr()
    assert code == 0, captured.err
    printed = [ANSI.sub("", line).rstrip() for line in captured.out.splitlines()]
    position = 0
    for line in expected:
        try:
            position = printed.index(line, position) + 1
        except ValueError:
            shown = "\n".join(printed)
            pytest.fail(f"README.md shows a line that `machdyn {' '.join(argv)}` does not print "
                        f"(or not in this order):\n{line}\nIt prints:\n{shown}")


def test_readme_python_example_runs(capsys):
    """The README's Python block runs as shown, and computes the operating point once."""
    text = README.read_text(encoding="utf-8")
    blocks = re.findall(r"^```python[ \t]*\n(.*?)^```", text, flags=re.M | re.S)
    assert blocks, "README.md has no python block"
    import machdyn.analysis.operating as operating

    calls = []
    original = operating.operating_point

    def counting(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    code = blocks[0]
    single, rest = code.split("result = ", 1)  # one pose first, then the sweep
    namespace: dict = {}
    operating.operating_point = counting
    try:
        exec(compile(single, "README.md", "exec"), namespace)  # noqa: S102
    finally:
        operating.operating_point = original
    assert len(calls) == 1
    exec(compile("result = " + rest, "README.md", "exec"), namespace)  # noqa: S102
    assert namespace["modes"].frequency_hz[0] > 40
    assert namespace["result"].frequency_hz.shape[0] == 3
    assert capsys.readouterr().out.strip()
