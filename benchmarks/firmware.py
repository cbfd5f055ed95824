"""The generated C cross-compiled for microcontrollers: code size and stack per robot.

Builds every closed-form built-in's solver, freestanding (no C library header: the maths through
the solver's macros, mapped to the compiler's builtins), -O2 -Wall -Wextra -Werror, with the zig
toolchain from PyPI (``pip install ziglang``: clang and every target in one wheel) for

- **Cortex-M7** with its double-precision FPU (``-mcpu=cortex_m7+fp_armv8d16``, hard float), and
- **Cortex-M4F**, whose FPU is single precision: every double operation is a call into the
  compiler's soft-float library (``__aeabi_dadd`` ...), linked by the firmware's toolchain;
- **Cortex-M4F, single precision**: the solver generated with ``--real float``, every operation
  on its FPU;

and prints, per robot and target, the code size (.text bytes) and the deepest stack of its
entry points (the compiler's own figures, ``-Wframe-larger-than=0``: each entry point's frame plus
the solver's, which all but _fk call).

With ``--instructions`` (and valgrind), also the x86-64 instructions of every single ``_ik``
call (host gcc -O2, callgrind dumping after each call) on 1,000 random configurations' poses
and, for six-joint arms, on 1,000 where det J = 0 and the same moved 1e-9 rad off it (where the
solver's rare-case blocks run): mean and largest per call, the figure a real-time budget needs.

    python benchmarks/firmware.py            # every built-in, both targets
    python benchmarks/firmware.py ur5 puma560 --instructions
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import re
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

import ikgen  # noqa: E402
from ikgen.codegen.printers import C_MATH  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peers import _cc  # noqa: E402  (the host C compiler, as the other benchmarks find it)

# target: (compiler flags, the solver's floating-point type)
TARGETS = {
    "cortex-m7": (["-target", "thumb-freestanding-eabihf", "-mcpu=cortex_m7+fp_armv8d16"], "double"),
    "cortex-m4f": (["-target", "thumb-freestanding-eabihf", "-mcpu=cortex_m4"], "double"),
    "m4f-float": (["-target", "thumb-freestanding-eabihf", "-mcpu=cortex_m4"], "float"),
}
FLAGS = ["-std=c99", "-O2", "-ffreestanding", "-fno-math-errno", "-fno-unwind-tables",
         "-fno-asynchronous-unwind-tables", "-Wall", "-Wextra", "-Werror"]


class NoToolchain(Exception):
    """The cross compiler is not installed."""


def zig_cc() -> list[str]:
    """The command of zig's C compiler, from the ziglang wheel."""
    if importlib.util.find_spec("ziglang") is None:
        raise NoToolchain("the zig toolchain is not installed (pip install ziglang)")
    return [sys.executable, "-m", "ziglang", "cc"]


def elf_text_size(path: Path) -> int:
    """Bytes of code (the executable sections) in a 32-bit little-endian ELF object."""
    data = path.read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 1:
        raise ValueError(f"{path}: not a 32-bit ELF object")
    shoff, = struct.unpack_from("<I", data, 0x20)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x2E)
    total = 0
    for i in range(shnum):
        _, _, flags, _, _, size = struct.unpack_from("<IIIIII", data, shoff + i * shentsize)
        if flags & 0x4:  # SHF_EXECINSTR
            total += size
    return total


def cross_compile(name: str, target: str, work: Path) -> dict:
    """Build built-in ``name``'s solver for ``target``: {text, stack}; raises
    CalledProcessError (with the compiler's messages) where it does not build cleanly."""
    flags, real = TARGETS[target]
    src = work / f"{name}-{real}"
    ikgen.generate(ikgen.load(name), "c", src, real=real)
    upper = name.upper()
    suffix = "f" if real == "float" else ""
    macros = [f"-D{upper}_IK_NO_MATH_H", *(f"-D{upper}_IK_{m}=__builtin_{fn}{suffix}" for m, fn in C_MATH.items())]
    obj = work / f"{name}-{target}.o"
    r = subprocess.run([*zig_cc(), *flags, *FLAGS, *macros, "-Wno-error=frame-larger-than",
                        "-Wframe-larger-than=0", "-c", str(src / f"{name}_ik.c"), "-o", str(obj)],
                       capture_output=True, text=True)
    other = [ln for ln in r.stderr.splitlines() if "warning:" in ln and "frame-larger-than" not in ln]
    if r.returncode != 0 or other:
        raise subprocess.CalledProcessError(r.returncode or 1, r.args, r.stdout, r.stderr)
    frames = {m.group(2): int(m.group(1))
              for m in re.finditer(r"stack frame size \((\d+)\) exceeds limit \(0\) in '(\w+)'", r.stderr)}
    solve = frames.get(f"{name}_solve_", 0)
    # every entry point but _fk calls the solver (its own frame, where the compiler kept it apart)
    stack = {fn: frames.get(fn, 0) + (solve if fn != f"{name}_fk" else 0)
             for fn in (f"{name}_ik", f"{name}_ik_limited", f"{name}_ik_nearest", f"{name}_fk")}
    return {"text": elf_text_size(obj), "stack": stack}


DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "{n}_ik.h"
int main(int argc, char **argv)
{{
    const long n = argc > 2 ? atol(argv[2]) : 0;
    double *p = malloc(16 * (size_t)n * sizeof(double)), s[{N}_IK_MAX_SOLUTIONS][{N}_IK_DOF];
    FILE *f = fopen(argv[1], "rb");
    long i, total = 0;
    if (!p || !f || fread(p, sizeof(double), 16 * (size_t)n, f) != 16 * (size_t)n) return 1;
    for (i = 0; i < n; ++i) total += {n}_ik(p + 16 * i, s);
    printf("%ld\\n", total);
    return 0;
}}
"""


def instructions_per_call(name: str, poses, work: Path) -> list[int]:
    """x86-64 instructions of each ``<name>_ik`` call on ``poses`` (N, 4, 4), under callgrind."""
    import numpy as np

    src = work / f"host-{name}"
    ikgen.generate(ikgen.load(name), "c", src)
    (src / "drv.c").write_text(DRIVER.format(n=name, N=name.upper()))
    exe = src / "drv"
    subprocess.run([_cc(), "-std=c99", "-O2", "-I", str(src), str(src / "drv.c"), str(src / f"{name}_ik.c"), "-o",
                    str(exe), "-lm"], check=True, capture_output=True)
    np.ascontiguousarray(poses, dtype=np.float64).tofile(src / "poses.bin")
    dumps = src / "dumps"
    dumps.mkdir()
    subprocess.run(["valgrind", "--tool=callgrind", f"--dump-after={name}_ik", f"--toggle-collect={name}_ik",
                    "--dump-instr=no", f"--callgrind-out-file={dumps / 'out'}", str(exe), str(src / "poses.bin"),
                    str(len(poses))], check=True, capture_output=True)
    counts = []
    for f in dumps.iterdir():
        m = re.search(r"^summary: (\d+)", f.read_text(), flags=re.M)
        if m and int(m.group(1)) > 0:
            counts.append(int(m.group(1)))
    return counts


def instruction_rows(names: list[str], n: int = 1000) -> list[list[str]]:
    """Per robot: mean and largest instructions per _ik call on random and near-singular poses."""
    import numpy as np

    import singular

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            robot = ikgen.load(name)
            q = np.random.default_rng(0).uniform(-math.pi, math.pi, (n, robot.dof))
            sets = {"random": robot.fk(q)}
            if robot.dof == 6 and not any(j.prismatic for j in robot.joints):
                qs, k = singular.det_configs(robot, n, np.random.default_rng(1))
                near = qs.copy()
                near[np.arange(len(qs)), k] += 1e-9
                sets["det J = 0, and 1e-9 off"] = robot.fk(np.concatenate([qs, near]))
            for label, poses in sets.items():
                c = instructions_per_call(name, poses, Path(tmp) / label.replace(" ", "_").replace(",", ""))
                rows.append([name, label, f"{np.mean(c):.0f}", f"{max(c)}"])
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("robots", nargs="*", help="built-in robots (default: every closed-form one without locked joints)")
    p.add_argument("--instructions", action="store_true",
                   help="also x86-64 instructions per _ik call, mean and largest (needs valgrind)")
    args = p.parse_args(argv)
    names = args.robots or [n for n in ikgen.robotfile.builtin_names() if _closed_form(n)]
    if args.instructions:
        if shutil.which("valgrind") is None:
            print("instructions not measured: valgrind is not installed")
        else:
            print(f"{'robot':<16} {'poses':<26} {'mean':>6} {'largest':>8}   (x86-64 instructions per _ik call)")
            for r in instruction_rows(names):
                print(f"{r[0]:<16} {r[1]:<26} {r[2]:>6} {r[3]:>8}")
    try:
        zig_cc()
    except NoToolchain as e:
        print(f"not measured: {e}")
        return 0
    print(f"{'robot':<16} {'target':<11} {'.text bytes':>11} {'stack _ik':>10} {'_ik_limited':>11} "
          f"{'_ik_nearest':>11} {'_fk':>5}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            for target in TARGETS:
                r = cross_compile(name, target, Path(tmp))
                s = r["stack"]
                print(f"{name:<16} {target:<11} {r['text']:>11} {s[f'{name}_ik']:>10} {s[f'{name}_ik_limited']:>11} "
                      f"{s[f'{name}_ik_nearest']:>11} {s[f'{name}_fk']:>5}")
    return 0


def _closed_form(name: str) -> bool:
    """Whether the built-in has a closed form without locked joints (the drivers call `_ik(pose, sol)`)."""
    try:
        return not ikgen.classify(ikgen.load(name)).locked
    except ikgen.NoClosedForm:
        return False


if __name__ == "__main__":
    sys.exit(main())
