"""gadgetpy.kernel_cache: numba's cache keyed by the package's source, so that a kernel compiled
from other sources is never loaded.

numba reuses a cached kernel while the kernel's own file is unchanged, even when a function it
calls from another file has changed (numba issue #1833): the end-to-end test below builds that
case (a kernel in a.py calling b.py's function, then b.py edited) and fails if the stale kernel
comes back."""
import os
import subprocess
import sys
import textwrap

from gadgetpy import kernel_cache

A = """
from numba import njit
from fakepkg.b import g

@njit(cache=True)
def f():
    return g() + 1
"""

B = """
from numba import njit

@njit(cache=True)
def g():
    return {value}
"""

SCRIPT = """
import os, sys
sys.path.insert(0, {tmp!r})
from gadgetpy.kernel_cache import configure
env = {{"NUMBA_CACHE_DIR": {cache!r}}}
os.environ["NUMBA_CACHE_DIR"] = configure(environ=env, package={pkg!r})
import fakepkg.a
print(fakepkg.a.f())
"""


def _package(tmp_path, value):
    pkg = tmp_path / "fakepkg"
    pkg.mkdir(exist_ok=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text(A)
    (pkg / "b.py").write_text(B.format(value=value))
    return pkg


def _run(tmp_path, pkg):
    script = SCRIPT.format(tmp=str(tmp_path), cache=str(tmp_path / "cache"), pkg=str(pkg))
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], capture_output=True, text=True,
                         env={**os.environ, "NUMBA_NUM_THREADS": "1"}, timeout=600)
    assert out.returncode == 0, out.stderr
    return int(out.stdout.split()[-1])


def test_a_changed_callee_in_another_file_is_compiled_afresh(tmp_path):
    pkg = _package(tmp_path, 1)
    assert _run(tmp_path, pkg) == 2
    assert _run(tmp_path, pkg) == 2  # from the cache
    (pkg / "b.py").write_text(B.format(value=10))  # a.py, the cached kernel's own file, unchanged
    assert _run(tmp_path, pkg) == 11


def test_the_directory_follows_the_source_and_the_environment(tmp_path):
    pkg = _package(tmp_path, 1)
    env = {}
    first = kernel_cache.configure(environ=env, package=str(pkg))
    assert os.path.dirname(first) == str(pkg / "__pycache__") and env["NUMBA_CACHE_DIR"] == first
    os.makedirs(first)
    assert kernel_cache.configure(environ={}, package=str(pkg)) == first  # same source, same directory
    (pkg / "b.py").write_text(B.format(value=3))
    second = kernel_cache.configure(environ={}, package=str(pkg))
    assert second != first and not os.path.exists(first)  # the stale directory of the package is removed
    # a user's NUMBA_CACHE_DIR is the root; a child process inherits the configured directory itself
    user = kernel_cache.configure(environ={"NUMBA_CACHE_DIR": str(tmp_path / "mine")}, package=str(pkg))
    assert os.path.dirname(user) == str(tmp_path / "mine")
    assert kernel_cache.configure(environ={"NUMBA_CACHE_DIR": user}, package=str(pkg)) == user
