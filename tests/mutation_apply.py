"""Re-check one mutmut mutant by hand: apply it to the work tree's file, run the tests
named, put the file back (docs/testing.md, "killed on re-check").

``python tests/mutation_apply.py --generate`` writes the mutants into ``mutants/`` (mutmut's
own generation, without the traced run of the whole selection that ``mutmut run`` starts
with: minutes instead of hours on two cores). ``python tests/mutation_apply.py NAME
[PYTEST ARGS]`` replaces the function of ``NAME`` (as ``mutmut show NAME`` prints it) in
its source file with the mutant's, runs ``python -m pytest -q -x PYTEST ARGS`` on it and
restores the file whatever happens; it prints ``killed`` (a test failed) or ``survived``
(pytest's other exit codes as they are). For example::

    python tests/mutation_apply.py 'fdm_bridge.autopilot.tecs.x__schedule__mutmut_79' \\
        tests/fdm_bridge/test_tecs.py -k gains_scale
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

MUTANTS = Path("mutants")
_FUNCTIONS = (ast.FunctionDef, ast.AsyncFunctionDef)


def generate() -> None:
    """mutmut's mutant generation alone, into ``mutants/`` (mutmut 3's internals)."""
    from mutmut import __main__ as mm

    mm.set_mutant_under_test("mutant_generation")
    mm.config()
    os.makedirs(mm.get_mutants_dir(), exist_ok=True)
    mm.copy_src_dir()
    mm.copy_also_copy_files()
    mm.setup_source_paths()
    mm.store_lines_covered_by_tests()
    print(mm.create_mutants(1))


def _function(tree: ast.Module, cls: str, name: str) -> ast.FunctionDef | ast.AsyncFunctionDef:
    body = tree.body
    if cls:
        body = next(n for n in body if isinstance(n, ast.ClassDef) and n.name == cls).body
    found = [n for n in body if isinstance(n, _FUNCTIONS) and n.name == name]
    if not found:
        raise SystemExit(f"mutation_apply: {cls + '.' if cls else ''}{name}: no such function")
    return found[0]


def mutated_text(name: str, root: Path = MUTANTS) -> tuple[Path, str]:
    """The source file of mutant ``name`` and its text with the mutant's function in place
    of the original (mutmut names a function's mutants ``MODULE.x_FUNCTION__mutmut_N``, a
    method's ``MODULE.xǁCLASSǁMETHOD__mutmut_N``)."""
    module, _, tail = name.rpartition(".x")
    mangled = "x" + tail
    function = mangled.split("__mutmut_")[0]
    cls, method = function.split("ǁ")[1:] if "ǁ" in function else ("", function[2:])
    path = Path(*module.split(".")).with_suffix(".py")
    if not path.exists():
        path = Path(*module.split(".")) / "__init__.py"
    if not (root / path).exists():
        raise SystemExit(f"mutation_apply: {root / path}: no mutants (run --generate first)")
    mutant_lines = (root / path).read_text().splitlines(keepends=True)
    lines = path.read_text().splitlines(keepends=True)
    m = _function(ast.parse("".join(mutant_lines)), cls, mangled)
    o = _function(ast.parse("".join(lines)), cls, method)
    new = mutant_lines[m.lineno - 1 : m.end_lineno]
    new[0] = new[0].replace(mangled, method, 1)
    shift = m.col_offset - o.col_offset  # a method's mutant sits at the class's indentation
    new = [line[shift:] if shift > 0 and line.strip() else line for line in new]
    new = [" " * -shift + line if shift < 0 and line.strip() else line for line in new]
    return path, "".join(lines[: o.lineno - 1] + new + lines[o.end_lineno :])


def main(argv: list[str]) -> int:
    if argv == ["--generate"]:
        generate()
        return 0
    if not argv:
        print(__doc__.splitlines()[0], file=sys.stderr)
        return 2
    path, text = mutated_text(argv[0])
    original = path.read_text()
    path.write_text(text)
    try:
        cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *argv[1:]]
        code = subprocess.run(cmd, check=False).returncode
    finally:
        path.write_text(original)
    verdict = {0: "survived", 1: "killed"}.get(code, f"pytest exit code {code}")
    print(f"{argv[0]}: {verdict}")
    return 0 if code in (0, 1) else code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
