"""Start-up: what a command imports, and the BLAS threads it computes on."""

from __future__ import annotations

import subprocess
import sys

from threadpoolctl import threadpool_info, threadpool_limits

from machdyn import cli


def _imported(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\n"
                          "print('\\n'.join(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True).stdout
    return set(out.split())


def test_check_imports_neither_scipy_nor_plotting():
    mods = _imported("import io, contextlib\nfrom machdyn.cli import main\n"
                     "with contextlib.redirect_stdout(io.StringIO()):\n"
                     "    assert main(['check']) == 0")
    assert "machdyn.analysis.check" in mods  # the command ran
    heavy = sorted(m for m in mods if m.split(".")[0] in ("scipy", "matplotlib"))
    assert not heavy, heavy[:5]


def test_help_imports_no_library_module():
    mods = _imported("from machdyn.cli import main\ntry:\n    main(['--help'])\n"
                     "except SystemExit:\n    pass")
    assert "machdyn.cli" in mods
    assert not {m for m in mods if m.startswith(("machdyn.analysis", "machdyn.model.loader",
                                                 "scipy", "pydantic"))}


def test_schema_builds_no_validator_at_import():
    """The model file's schema builds one pydantic validator, ModelSpec's, when the first
    file is read (defer_build), not one per class at import."""
    out = subprocess.run([sys.executable, "-c", (
        "from machdyn.model import schema as s\n"
        "classes = [c for c in vars(s).values() if isinstance(c, type) and "
        "issubclass(c, s.Strict) and c is not s.Strict]\n"
        "print(len(classes), sum(c.__pydantic_complete__ for c in classes))\n"
        "from machdyn.model.loader import load\n"
        "from machdyn.examples import example_path\n"
        "load(example_path())\n"
        "print(*sorted(c.__name__ for c in classes if c.__pydantic_complete__))")],
        capture_output=True, text=True, check=True).stdout.split("\n")
    count, built = map(int, out[0].split())
    assert count > 30 and built == 0
    assert out[1] == "ModelSpec"


def test_only_the_command_line_freezes_its_objects_for_exit():
    """main() from the process's own command line spares the exit's garbage collections
    (gc.freeze); a caller passing argv keeps every object collectable."""
    import contextlib
    import gc
    import io

    before = gc.get_freeze_count()
    with contextlib.redirect_stdout(io.StringIO()):
        assert cli.main(["check"]) == 0
    assert gc.get_freeze_count() == before
    out = subprocess.run([sys.executable, "-c", (
        "import gc, io, contextlib, sys\n"
        "from machdyn.cli import main\n"
        "sys.argv = ['machdyn', 'check']\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main() == 0\n"
        "print(gc.get_freeze_count() > 0)")],
        capture_output=True, text=True, check=True).stdout
    assert out.strip() == "True"


def test_every_command_computes_on_one_blas_thread(monkeypatch):
    seen = []

    def record(args):
        seen.append([i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"])
        return 0

    monkeypatch.setattr(cli, "cmd_modes", record)
    with threadpool_limits(limits=2, user_api="blas"):
        before = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
        assert cli.main(["modes"]) == 0
        after = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
    assert seen and all(n == 1 for n in seen[0])
    assert after == before  # the caller's setting is given back
