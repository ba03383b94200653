"""How long bad input takes to be refused, and what the largest accepted inputs cost.
Run: python benchmarks/bad_input.py

The tests (tests/test_bad_input.py, tests/test_reduced_import.py, tests/test_executors.py)
check that every bad input is refused with exit code 2 and a message that names the file,
line or option; they assert no wall-clock time, because a time limit fails on a loaded
machine. The times are measured here instead. The rule they are held to: a refusal within
seconds, and the limits that bound time and memory (docs/model-format.md, "Limits")
checked before the work starts.

1. refusals through ``machdyn.cli.main`` in this process (best of 3);
2. the same as whole processes (``python -m machdyn``, with start-up);
3. reduced-matrix bundles: headers beyond the DOF limit (time and the peak of what numpy
   allocates), and a valid body at the limit, loaded and checked by ``load_reduced``;
4. ``--dask``: a loopback server that accepts and never answers (given up after
   ``CONNECT_TIMEOUT``), and a port nothing listens on.
"""

from __future__ import annotations

import contextlib
import io
import socket
import subprocess
import sys
import tempfile
import threading
import time
import tracemalloc
from pathlib import Path

import numpy as np

GOOD = """\
machdyn: 1
materials:
  steel: {E: 210.0e9, nu: 0.3, density: 7850}
sections:
  bar: {type: rectangle, width: 0.05, height: 0.03}
bodies:
  beam: {type: beam, start: [0, 0, 0], end: [1, 0, 0], section: bar, material: steel,
         elements: 4}
  block: {type: rigid, mass: 10, com: [1, 0, 0], inertia: [0.1, 0.1, 0.1]}
joints:
  - {name: clamp, type: fixed, bodies: [ground, beam], at: [0, 0, 0]}
  - {name: tip, type: fixed, bodies: [beam, block], at: [1, 0, 0]}
points:
  tip: {body: block, at: [1, 0, 0]}
"""


def _files(folder: Path) -> dict[str, str]:
    (folder / "utf16.yaml").write_bytes(GOOD.encode("utf-16"))
    bomb = ["machdyn: 1", "l0: &l0 [a, a, a, a, a, a, a, a, a, a]"]
    bomb += [f"l{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 10) + "]" for k in range(1, 9)]
    (folder / "bomb.yaml").write_text("\n".join(bomb) + "\nbodies: *l8\n")
    (folder / "deep.yaml").write_text("machdyn: 1\nbodies: " + "[" * 5000 + "]" * 5000 + "\n")
    (folder / "good.yaml").write_text(GOOD)
    chain = [f"  m{k}: {{mixture: [{{material: m{k - 1}, fraction: 0.5}}, "
             "{material: steel, fraction: 0.5}]}" for k in range(2000, 0, -1)]
    (folder / "chain.yaml").write_text(GOOD.replace(
        "  steel: {E: 210.0e9, nu: 0.3, density: 7850}\n",
        "\n".join(chain) + "\n  m0: {E: 110.0e9, nu: 0.3, density: 7000}\n"
        "  steel: {E: 210.0e9, nu: 0.3, density: 7850}\n").replace("material: steel,\n",
                                                                   "material: m2000,\n"))
    return {k: str(folder / f"{k}.yaml") for k in ("utf16", "bomb", "deep", "good", "chain")}


def _cases(f: dict[str, str]) -> list[tuple[str, list[str], int]]:
    return [
        ("UTF-16 model file", ["check", f["utf16"]], 2),
        ("alias bomb (1e9 values)", ["check", f["bomb"]], 2),
        ("5,000 levels of nesting", ["check", f["deep"]], 2),
        ("--gravity 0,nan,0", ["modes", "--gravity", "0,nan,0"], 2),
        ("--force at no such point", ["modes", f["good"], "--force", "0,0,-1", "--at", "x"], 2),
        ("frf --fmax 1e300", ["frf", f["good"], "--at", "tip", "--fmax", "1e300"], 2),
        ("frf --relative-to itself", ["frf", f["good"], "--at", "tip", "--relative-to",
                                      "tip"], 2),
        ("--dask 'tcp://127.0.0.1'", ["sweep", "--axis", "X=0", "--dask", "tcp://127.0.0.1"],
         2),
        ("check, chain of 2,000 mixtures", ["check", f["chain"], "--json"], 0),
    ]


def in_process(cases) -> None:
    from machdyn.cli import main

    print("1. through machdyn.cli.main (best of 3)")
    for name, args, want in cases:
        times = []
        for _ in range(3):
            t = time.perf_counter()
            with contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()):
                code = main(list(args))
            times.append(time.perf_counter() - t)
            assert code == want, (name, code)
        print(f"   {name:34s} exit {code}  {min(times):7.3f} s")


def as_processes(cases) -> None:
    print("2. as processes (python -m machdyn, start-up included)")
    for name, args, want in cases:
        t = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "machdyn", *args], capture_output=True,
                              text=True, timeout=600)
        elapsed = time.perf_counter() - t
        assert proc.returncode == want and "Traceback" not in proc.stderr, (name, proc.stderr)
        print(f"   {name:34s} exit {proc.returncode}  {elapsed:7.3f} s")


def _timed_peak(fn):
    tracemalloc.start()
    t = time.perf_counter()
    try:
        out = fn()
    finally:
        elapsed = time.perf_counter() - t
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return out, elapsed, peak


def _body_at_the_limit(n_nodes: int):
    """A free steel beam of ``n_nodes`` nodes, every node an interface node, no modes: a
    valid reduced body of 6 n_nodes DOF."""
    import machdyn
    from machdyn.reduced import ReducedBody
    from machdyn.sections import material, rectangle

    beam = machdyn.BeamBody("b", (0, 0, 0), (1.0, 0, 0), rectangle(0.05, 0.03),
                            material(210e9, 7850, nu=0.3), orientation=(0, 0, 1),
                            elements=n_nodes - 1)
    st = machdyn.prepare(machdyn.Model(bodies=(beam,)), dense=True)
    part = st.parts["b"]
    r = part.rigid_basis()
    inertia = (r.T @ np.asarray(st.M) @ r)[3:, 3:]
    return ReducedBody(part.nodes.copy(), tuple(range(n_nodes)), 6, 0, np.asarray(st.K),
                       np.asarray(st.M), beam.mass, part.centre.copy(), inertia)


def bundles(folder: Path) -> None:
    import scipy.io as sio
    import scipy.sparse as sp

    from machdyn.errors import ModelError
    from machdyn.io import reduced_import as ri

    print(f"3. reduced-matrix bundles (MAX_DOF = {ri.MAX_DOF:,})")
    body = _body_at_the_limit(ri.MAX_DOF // 6)
    ri.write_bundle(body, folder / "limit")
    _, t, peak = _timed_peak(lambda: ri.load_reduced(folder / "limit"))
    print(f"   valid body of {body.n_dof:,} DOF loaded and checked: {t:6.2f} s, "
          f"numpy peak {peak / 1e6:6.0f} MB")
    machine = folder / "machine.yaml"
    machine.write_text("machdyn: 1\nbodies:\n  b: {type: modal, bundle: limit/body.yaml}\n"
                       "joints:\n  - {name: clamp, type: fixed, bodies: [ground, b], "
                       "at: [0, 0, 0]}\n")
    from machdyn.cli import main

    t = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["check", str(machine)]) == 0
    print(f"   machdyn check of a machine holding it:  {time.perf_counter() - t:6.2f} s")
    manifest = (folder / "limit" / "body.yaml").read_text()
    for name, write in (
            ("Matrix Market header of 19,999 rows",
             lambda p: p.write_text("%%MatrixMarket matrix coordinate real symmetric\n"
                                    "19999 19999 1\n1 1 1.0\n")),
            ("sparse identity of 8,000 DOF (.mtx)",
             lambda p: sio.mmwrite(p, sp.identity(8000, format="coo")))):
        bad = folder / name.split()[0].lower()
        bad.mkdir()
        write(bad / "K.mtx")
        (bad / "body.yaml").write_text(manifest.replace("stiffness: matrices.npz:K",
                                                        "stiffness: K.mtx"))
        for f in ("matrices.npz",):
            (bad / f).write_bytes((folder / "limit" / f).read_bytes())

        def refuse(bad=bad):
            try:
                ri.load_reduced(bad)
            except ModelError:
                return
            raise AssertionError("accepted")

        _, t, peak = _timed_peak(refuse)
        print(f"   {name:38s} refused in {t:6.3f} s, numpy peak {peak / 1e6:5.1f} MB")


def dask() -> None:
    try:
        import distributed  # noqa: F401
    except ImportError:
        print("4. --dask: dask.distributed is not installed")
        return
    from machdyn.analysis.executors import CONNECT_TIMEOUT, DaskExecutor
    from machdyn.errors import MachdynError

    print("4. --dask (loopback only)")
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held = []

    def accept():
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    silent = server.getsockname()[1]
    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    closed = probe.getsockname()[1]
    probe.close()
    for name, port in (("server that accepts and never answers", silent),
                       ("port nothing listens on", closed)):
        t = time.perf_counter()
        try:
            DaskExecutor(f"tcp://127.0.0.1:{port}").close()
            raise AssertionError("connected")
        except MachdynError:
            pass
        print(f"   {name:38s} refused in {time.perf_counter() - t:6.2f} s "
              f"(CONNECT_TIMEOUT {CONNECT_TIMEOUT:g} s)")
    server.close()


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cases = _cases(_files(folder))
        in_process(cases)
        as_processes(cases)
        bundles(folder)
    dask()


if __name__ == "__main__":
    main()
