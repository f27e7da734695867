"""The C++ wrapper (c/include/syntrack.hpp): `make -C c cpp-test` builds its test (C++17,
-fno-exceptions -fno-rtti, every build of the library, g++ and clang++ when installed) and
passes; docs/deploy.md shows the example that test compiles, c/tests/cpp/example.hpp, as it is."""

import re
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
C_DIR = ROOT / "c"


def test_make_cpp_test_passes_in_every_build():
    done = subprocess.run(["make", "-s", "-C", str(C_DIR), "cpp-test"], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    builds = [line.removeprefix("== C++ ") for line in lines if line.startswith("== C++ ")]
    expected = ["double", "float"]
    if shutil.which("clang++"):
        expected += ["clang-double", "clang-float"]
    assert builds == expected
    passed, failed = re.fullmatch(r"(\d+) passed, (\d+) failed", lines[-1]).groups()
    # each build: a refused config, no config, configured later, reset/restore, a refused
    # step, and paper-eight's two checks (the C API, the file)
    assert (int(passed), int(failed)) == (7 * len(expected), 0)


def test_docs_show_the_example_the_test_compiles():
    example = (C_DIR / "tests" / "cpp" / "example.hpp").read_text()
    docs = (ROOT / "docs" / "deploy.md").read_text()
    assert f"```cpp\n{example}```\n" in docs
